# Kinect-like depth sensor, 60 deg horizontal field of view.
fov_deg: 60.0
rays: 128
range_min: 0.05
range_max: 5.5
clip: 8.0
