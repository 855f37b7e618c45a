image: trinary.pgm
resolution: 0.05
origin: [-1.0, 2.5, 0.0]
negate: 1
occupied_thresh: 0.6
free_thresh: 0.2
