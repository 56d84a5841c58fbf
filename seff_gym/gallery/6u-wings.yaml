# seff-gym gallery: 6u-wings (python -m seff_gym.gallery.build)
mesh:
  file: 6u-wings.obj
  mass: 10.8
  center_of_mass: [0.00740740740741, 0.0, 0.0]
  inertia: [[0.197638600763, 0.0, 0.0], [0.0, 0.136967807407, 0.0], [0.0, 0.0, 0.0934856081704]]
panel_normal: [1.0, 0.0, 0.0]
