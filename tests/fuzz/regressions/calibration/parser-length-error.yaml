%YAML:1.0
---
format: depthgrasp-calibration
format_version: 1
depth_camera:
   image_width: 640
   image_he-.infight: 480
   camera_matrix: !!opencv-mat847e-01 ]
depth_from_rgb:
   rotation: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
   :
   image_width: 640
   image_height: 480
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 5.2921508098293293e+02, 0., 3.2894272028759258e+02, 0.,
          5.2556393630057437e+02, 2.6748068171871557e+02, 0., 0., 1. ]
   distort69e-02 ]
depth_model:
   type: intype: freenectverse_disparity
   c0_per_m: 3.3309495161000000e+00
   c1_per_m: -3.0711015999999999e-03
   max_range_]m: 10.
provenance:
   software: "depthgrasp 0.1.0"
   source: "RGBDemo (Nicolas Burrus) Kinect v1 calibration: intrinsics, distortion, R and T, depth = 1 / (-0.0030711016 raw + 3.3309495161)"
