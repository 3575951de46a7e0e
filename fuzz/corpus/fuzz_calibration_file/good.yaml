format_version: 1
camera_name: "d435_front"
color:
  width: 640
  height: 480
  fx: 612.405
  fy: 610.649
  ppx: 314.251
  ppy: 237.778
  model: inverse_brown_conrady
  coeffs: [0, 0, 0, 0, 0]
  source: "factory"
depth:
  scale_m: 0.001
  T_color_depth:
    rotation:
      - [1, 0, 0]
      - [0, 1, 0]
      - [0, 0, 1]
    translation_m: [0.0146, -0.00012, 0.00048]
T_base_cam:
  rotation:
    - [0, -0.70710678118654757, 0.70710678118654757]
    - [-1, 0, 0]
    - [0, -0.70710678118654757, -0.70710678118654757]
  translation_m: [0.9, 0.05, 0.62]
  method: "handeye_park"
  date: "2026-12-13"
  samples: 15
  residual_rotation_deg: 0.08
  residual_translation_mm: 1.2
