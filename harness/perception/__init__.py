"""Simulated depth perception: cameras, MuJoCo depth/segmentation rendering, sensor noise,
point clouds and multi-view TSDF fusion.

Conventions shared by every module:
- Camera frames are OpenCV (x right, y down, z forward); `camera.CameraPose` converts to and
  from MuJoCo's camera frame (x right, y up, looking along -z).
- Pixel (row v, column u) covers [u, u+1) x [v, v+1); its centre is (u + 0.5, v + 0.5).
- Depth images are float32 planar z in metres; invalid pixels (background, beyond the far
  plane, sensor dropouts) are `camera.INVALID_DEPTH_M` (0.0).
"""
