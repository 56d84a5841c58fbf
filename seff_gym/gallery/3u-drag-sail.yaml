# seff-gym gallery: 3u-drag-sail (python -m seff_gym.gallery.build)
mesh:
  file: 3u-drag-sail.obj
  mass: 4.4
  center_of_mass: [0.0, 0.0, -0.0177272727273]
  inertia: [[0.207236439394, 0.0, 0.0], [0.0, 0.207236439394, 0.0], [0.0, 0.0, 0.309728333333]]
panel_normal: [0.0, 0.0, -1.0]
