"""Writes the binary test files of tests/test_maps.py (run once; the outputs are committed).

    python tests/data/maps/make_data.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent

# Image rows top to bottom. With occupied_thresh 0.6 and free_thresh 0.2,
# p = (255 - v) / 255: 204 gives p = free_thresh and 102 gives p = occupied_thresh exactly.
TRINARY = np.array(
    [
        [0, 254, 204, 101],
        [102, 205, 255, 128],
        [254, 254, 0, 254],
    ],
    dtype=np.uint8,
)
# (255, 255, 0): mean 170 (unknown at 0.65 / 0.196), luma 226 (free); (0, 0, 255): mean 85 (occupied).
RGB = np.array(
    [
        [[255, 255, 0], [0, 0, 255]],
        [[255, 255, 255], [0, 0, 0]],
    ],
    dtype=np.uint8,
)
RGBA = np.array([[[255, 255, 255, 0], [255, 255, 255, 255]]], dtype=np.uint8)
RAW = np.array([[0, 100, 255, 50]], dtype=np.uint8)


def main() -> None:
    Image.fromarray(TRINARY, mode="L").save(HERE / "trinary.pgm")
    Image.fromarray(TRINARY, mode="L").save(HERE / "trinary.png")
    Image.fromarray(RGB, mode="RGB").save(HERE / "rgb.png")
    Image.fromarray(RGBA, mode="RGBA").save(HERE / "rgba.png")
    Image.fromarray(RAW, mode="L").save(HERE / "raw.png")
    small = (HERE / "small.map").read_text()
    (HERE / "crlf.map").write_bytes(small.replace("\n", "\r\n").encode("ascii"))


if __name__ == "__main__":
    main()
