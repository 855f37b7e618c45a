"""Every limit on what the library and the command line accept, in one place (docs/cli.md, "Limits").

Each limit is checked before the work or the memory it bounds: file sizes
before reading, image sizes from the header, ``.npz`` array shapes from the
array headers, counts before a loop or a list is built. Going past one is bad
input (:class:`~ompl_checkreset.errors.ConfigError`, exit code 2), never a
``MemoryError`` or an endless run. The figures quoted were measured on a
2-core machine (issue 17).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

# -- the world -------------------------------------------------------------------------

# World width and height, cells (also a map file's and a map image's): a planning raster
# holds 2 x 2 sub-cells per cell, so 4096 x 4096 cells make rasters of ~70 MB each.
MAX_SIDE = 4096
# Moving obstacles: a step of 10 000 on the default 500 x 500 world takes ~0.4 s
# (checks and replans against every footprint), so an episode of ~700 steps takes minutes.
MAX_OBSTACLES = 10_000
# Step limit of an episode (the presets use at most 6000).
MAX_STEPS = 1_000_000
# obstacle_count x max_steps: a trace keeps every obstacle's position at every step; an
# episode of 10^7 obstacle-steps peaks at ~0.7 GB and its replay at ~1.9 GB.
MAX_OBSTACLE_STEPS = 10_000_000
# max_steps x dt, time units: a recording's time line is int64 nanoseconds (at most ~9.2e9 s).
MAX_SIM_TIME = 1e9
# Robot and obstacle speeds, cells per time unit: a footprint grows by speed x time, which must stay
# a finite number (10^6 x MAX_SIM_TIME is); a world is at most 4096 cells across anyway.
MAX_SPEED = 1e6
# Robots of a fleet: a step of 64 crossing robots takes ~1 s (each tests every other's announced path).
MAX_ROBOTS = 64
# Depth of the escape test, steps (CheckResetConfig.escape_horizon): its cost grows with its cube (one pass
# of that many layers, each over an area growing with the square of the steps so far), and beyond a few
# hundred steps every footprint covers a maze anyway.
MAX_ESCAPE_HORIZON = 200

# -- the benchmark -----------------------------------------------------------------------

# Seeds of one sweep (each is an episode per planner, policy and scenario).
MAX_SEEDS = 100_000
# Wall-clock limit per episode, seconds (one day; `inf` would overflow the deadline's clock).
MAX_TIMEOUT_S = 86_400.0

# -- files ----------------------------------------------------------------------------------

# A TOML scenario: its static_map rows for a MAX_SIDE x MAX_SIDE world take ~17 MB.
MAX_SCENARIO_BYTES = 32 * 2**20
# A Moving AI .map: MAX_SIDE rows of MAX_SIDE characters take ~17 MB (twice that for CRLF and padding).
MAX_MAP_BYTES = 32 * 2**20
# A Moving AI .scen: the benchmark's largest are a few hundred KB (one line per problem).
MAX_SCEN_BYTES = 8 * 2**20
# A ROS map_server .yaml: a handful of keys.
MAX_YAML_BYTES = 2**20
# YAML nesting depth (a ROS map file is one flat mapping; the origin a list in it).
MAX_YAML_DEPTH = 16
# A map image file (its pixels are limited from the header, to MAX_SIDE x MAX_SIDE): 4096 x 4096
# RGBA pixels take 64 MiB uncompressed.
MAX_IMAGE_BYTES = 80 * 2**20
# A trace (.npz): the sum of its arrays' sizes as their headers declare them; the largest trace
# within the limits above (10^7 obstacle-steps, a 4096 x 4096 map) takes ~300 MB.
MAX_TRACE_BYTES = 512 * 2**20
# Members of a trace's zip archive (a trace has 21).
MAX_TRACE_MEMBERS = 64
# Characters of a trace's footprint name (disc, square or risk).
MAX_TRACE_STRING = 16
# Vertices of all the plans of a trace (a replan every step of MAX_STEPS, ~10 vertices each).
MAX_PLAN_POINTS = 10 * MAX_STEPS
# Magnitude of any number in a trace: far beyond a world (MAX_SIDE cells) or an episode (MAX_SIM_TIME),
# and small enough that footprint radii (speed x time) stay finite in a recording's float32.
MAX_TRACE_VALUE = 1e12

# -- messages --------------------------------------------------------------------------------

# Characters of user data quoted in an error message (errors.quote); a message stays one short line.
QUOTE_CHARS = 60
# Characters of a file name quoted in an error message, and of a library's own message.
QUOTE_PATH_CHARS = 120
# Characters of the one error line the command line prints (longer ones are cut).
MAX_ERROR_LINE = 300


def read_bounded(path: str | Path, field: str, limit: int, what: str = "file") -> bytes:
    """The bytes of ``path``, refused (:class:`ConfigError` naming ``field``) past ``limit`` bytes.

    A regular file's size is checked before reading; anything else (``/dev/zero``,
    a pipe) is read up to ``limit + 1`` bytes and refused if that much came.
    """
    from ompl_checkreset.errors import ConfigError, quote  # errors imports this module's constants

    p = Path(path)
    name = quote(str(p), QUOTE_PATH_CHARS)
    too_big = f"a {what} may have at most {limit} bytes ({limit / 2**20:g} MiB)"
    try:
        with p.open("rb") as f:
            st = os.fstat(f.fileno())
            if stat.S_ISREG(st.st_mode) and st.st_size > limit:
                raise ConfigError(field, f"{name} is {st.st_size} bytes; {too_big}")
            data = f.read(limit + 1)
    except OSError as e:
        raise ConfigError(field, f"cannot read {what} {name}: {e.strerror or e}") from None
    if len(data) > limit:
        raise ConfigError(field, f"{name} holds more than {limit} bytes; {too_big}")
    return data
