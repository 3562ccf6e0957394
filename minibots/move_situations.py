"""The situations of the surrogate's cell moves and the fields of a sample (numba-free:
the kernels fold them in; ``motion.move_calibration`` is their file).

A cell move starts from rest (physics.md 9), so what it takes depends on the heading the
robot starts with relative to the move, and on the move's length. A situation is
(phase, turn, length): ``after`` a move whose direction is ``turn`` x 45 degrees clockwise
of this one's (the robot then faces about that way), or the ``first`` move of an episode
from a heading uniform in the 45-degree sector ``turn`` x 45 degrees clockwise of the move;
length straight (1 cm) or diagonal. Each sample (``FIELDS``) is one ode move: its
duration, the time the centre first got ``DEPART`` of the way (``depart_s``), the centre's
path, how far along it got (1 unless stalled), and for diagonal moves the side point its
centre passed over first (+1 left, -1 right, 0 none).
"""

PHASES = ("first", "after")
LENGTHS = ("straight", "diagonal")
TURNS = 8
SITUATIONS = tuple((phase, turn, length) for phase in PHASES for turn in range(TURNS)
                   for length in LENGTHS)
FIELDS = ("duration_s", "depart_s", "path_cm", "progress", "side")
DEPART = 0.05          # depart_s: the centre has gone this fraction of the way


def situation_index(first: bool, turn: int, diagonal: bool) -> int:
    """Row of a situation in SITUATIONS (and in the surrogate's tables)."""
    return ((0 if first else 1) * TURNS + turn % TURNS) * 2 + int(diagonal)


def name(situation) -> str:
    phase, turn, length = situation
    return f"{phase}_turn{turn * 45}_{length}"
