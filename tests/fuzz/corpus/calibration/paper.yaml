%YAML:1.0
---
format: depthgrasp-calibration
format_version: 1
depth_camera:
   image_width: 640
   image_height: 480
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 5.9421434211923247e+02, 0., 3.3930780975300314e+02, 0.,
          5.9104053696870778e+02, 2.4273913761751615e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 5
      dt: d
      data: [ 0., 0., 0., 0., 0. ]
depth_model:
   type: tangent
   K_m: 1.2360000000000000e-01
   H_rad: 3.5000000000000000e-04
   L_rad: 1.1799999999999999e+00
   O_m: 3.6999999999999998e-02
   max_range_m: 10.
provenance:
   software: "depthgrasp 0.1.0"
   source: "source paper: depth intrinsics fx, fy, cx, cy and tangent model K = 12.36 cm, H = 3.5e-4 rad, L = 1.18 rad, O = 3.7 cm; no distortion, no RGB camera"
