"""The eye-region landmark layout shared by the renderer, the readers and the CLGM (thesis §2.3.4, §5.5).

UnityEyes order, used everywhere in the project: 16 interior-margin (lid) points, 7 caruncle points,
32 limbus points — 55 in all. The margin runs from one eye corner (index 0) over the upper lid to the
other corner (index 8) and back along the lower lid. The *iris centre* is the mean of the 32 limbus
points in the image. The CLGM landmark set (17) is the 16 margin points and the iris centre.
"""

from __future__ import annotations

__all__ = ["NUM_MARGIN", "NUM_CARUNCLE", "NUM_LIMBUS", "NUM_LANDMARKS", "MARGIN", "CARUNCLE", "LIMBUS",
           "EYE_CORNERS", "NUM_CLGM_LANDMARKS"]

NUM_MARGIN, NUM_CARUNCLE, NUM_LIMBUS = 16, 7, 32
NUM_LANDMARKS = NUM_MARGIN + NUM_CARUNCLE + NUM_LIMBUS
MARGIN = slice(0, NUM_MARGIN)
CARUNCLE = slice(NUM_MARGIN, NUM_MARGIN + NUM_CARUNCLE)
LIMBUS = slice(NUM_MARGIN + NUM_CARUNCLE, NUM_LANDMARKS)
EYE_CORNERS = (0, 8)  # indices of the two eye corners in the margin
NUM_CLGM_LANDMARKS = NUM_MARGIN + 1  # 16 lid points + iris centre
