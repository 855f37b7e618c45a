image: [trinary.pgm
resolution: 0.05
