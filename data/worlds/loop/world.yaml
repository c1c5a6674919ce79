# Sightline world (format: frontends/io/world_file.h)
name: loop
map: map.yaml
robot:
  start: [1, 1, 0]
  radius: 0.25
laser:
  beams: 361
  fov_deg: 180
  max_range: 8
  range_noise: 0.01
  rate_hz: 5
  pose_on_robot: [0, 0, 0]
odometry:
  alphas: [0.03, 0.005, 0.03, 0.005]
target:
  family: tag36h11
  tags:
    - {id: 0, size: 0.2, position: [0.12, 0, 0.6], facing_deg: 0}
    - {id: 1, size: 0.2, position: [0, 0.12, 0.6], facing_deg: 90}
    - {id: 2, size: 0.2, position: [-0.12, 0, 0.6], facing_deg: 180}
    - {id: 3, size: 0.2, position: [0, -0.12, 0.6], facing_deg: -90}
detection:
  pixel_noise: 0.5
  max_view_angle_deg: 75
  rate_hz: 10
  min_tag_px: 12
cameras:
  - id: cam01
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [4.8, 0.05, 2.5]
    rpy_deg: [-112.470293523898, 0, -74.8141627377987]
  - id: cam02
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [12.4, 1.95, 2.5]
    rpy_deg: [-112.470293523898, 0, -105.185837262201]
  - id: cam03
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [20, 0.05, 2.5]
    rpy_deg: [-112.470293523898, 0, -74.8141627377987]
  - id: cam04
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [27.6, 1.95, 2.5]
    rpy_deg: [-112.470293523898, 0, -105.185837262201]
  - id: cam05
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [35.2, 0.05, 2.5]
    rpy_deg: [-112.470293523898, 0, -74.8141627377987]
  - id: cam06
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [38.05, 4, 2.5]
    rpy_deg: [-112.470293523898, 0, -15.1858372622014]
  - id: cam07
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [39.95, 10, 2.5]
    rpy_deg: [-112.470293523898, 0, 15.1858372622014]
  - id: cam08
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [35.2, 12.05, 2.5]
    rpy_deg: [-112.470293523898, 0, 74.8141627377987]
  - id: cam09
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [27.6, 13.95, 2.5]
    rpy_deg: [-112.470293523898, 0, 105.185837262201]
  - id: cam10
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [20, 12.05, 2.5]
    rpy_deg: [-112.470293523898, 0, 74.8141627377987]
  - id: cam11
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [12.4, 13.95, 2.5]
    rpy_deg: [-112.470293523898, 0, 105.185837262201]
  - id: cam12
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [4.8, 12.05, 2.5]
    rpy_deg: [-112.470293523898, 0, 74.8141627377987]
  - id: cam13
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [0.05, 10, 2.5]
    rpy_deg: [-112.470293523898, 0, -164.814162737799]
  - id: cam14
    resolution: [640, 480]
    intrinsics: [457.007362157477, 457.007362157477, 319.5, 239.5]
    distortion: [-0.08, 0.01, 0, 0, 0]
    max_range: 8
    position: [1.95, 4, 2.5]
    rpy_deg: [-112.470293523898, 0, 164.814162737799]
