# seff-gym gallery: 12u-dish (python -m seff_gym.gallery.build)
mesh:
  file: 12u-dish.obj
  mass: 21.2
  center_of_mass: [0.0, 0.0, 0.0154269810847]
  inertia: [[0.409754225978, 0.0, 0.0], [0.0, 0.409754225978, 0.0], [0.0, 0.0, 0.201974635569]]
panel_normal: [1.0, 0.0, 0.0]
