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
      data: [ -2.6386489753128833e-01, 9.9966832163729757e-01,
          -7.6275862143610667e-04, 5.0350940090814270e-03,
          -1.3053628089976321e+00 ]
rgb_camera:
   image_width: 640
   image_height: 480
   camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 5.2921508098293293e+02, 0., 3.2894272028759258e+02, 0.,
          5.2556393630057437e+02, 2.6748068171871557e+02, 0., 0., 1. ]
   distortion_coefficients: !!opencv-matrix
      rows: 1
      cols: 5
      dt: d
      data: [ 2.6451622333009589e-01, -8.3990749424620825e-01,
          -1.9922302173693159e-03, 1.4371995932897616e-03,
          9.1192465078713847e-01 ]
depth_from_rgb:
   rotation: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 9.9984628826577793e-01, -1.4779096108364480e-03,
          1.7470421412464927e-02, 1.2635359098409581e-03,
          9.9992385683542895e-01, 1.2275341476520762e-02,
          -1.7487233004436643e-02, -1.2251380107679535e-02,
          9.9977202419716948e-01 ]
   translation_m: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ -1.9792550277216193e-02, 8.5293531401120742e-04,
          1.1254616236441769e-02 ]
depth_model:
   type: inverse_disparity
   c0_per_m: 3.3309495161000000e+00
   c1_per_m: -3.0711015999999999e-03
   max_range_m: 10.
provenance:
   software: "depthgrasp 0.1.0"
   source: "RGBDemo (Nicolas Burrus) Kinect v1 calibration: intrinsics, distortion, R and T, depth = 1 / (-0.0030711016 raw + 3.3309495161)"
