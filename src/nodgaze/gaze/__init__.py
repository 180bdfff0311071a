"""3D gaze estimation: networks, CLGM, Lightning systems (thesis chapter 5)."""
