%YAML:1.depth_camera:
   image_width: 640
   image_height: 480
‹‹0
-
Ú 