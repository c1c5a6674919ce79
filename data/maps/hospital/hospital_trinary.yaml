# Derived by Sightline from hospital.yaml (upstream): free_thresh lowered from
# 0.25 to 0.196 (ROS 1 map_saver's value) so the image's unknown grey (205,
# p_occ = 0.196) stays unknown instead of reading as free. See ../SOURCES.md.
image: hospital.pgm
mode: trinary
resolution: 0.05
origin: [-13.4, -35.7, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
