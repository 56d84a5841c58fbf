# seff-gym gallery: broadband-flat (python -m seff_gym.gallery.build)
mesh:
  file: broadband-flat.obj
  mass: 262.0
  center_of_mass: [0.23358778626, 0.0, 0.0]
  inertia: [[48.2008333333, 0.0, 0.0], [0.0, 551.283527481, 0.0], [0.0, 0.0, 584.750194148]]
panel_normal: [0.0, 1.0, 0.0]
