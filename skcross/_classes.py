"""The crossing states a pose is labelled with: C, NC and LONG.

A module of its own below every layer that names them (data sets, models,
deploy, tracking, metrics, model selection), so none imports another for
them. Not under :mod:`skcross.pose`: the pose layer reads keypoints and
never labels.
"""

__all__ = ["CLASSES"]

#: The three crossing states, in the order of the paper's Table I.
CLASSES = ("C", "NC", "LONG")
