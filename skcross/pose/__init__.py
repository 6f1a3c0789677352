"""Pose input layer: keypoint layouts, input conventions, conversion, selection, normalization.

Private modules; their public names are re-exported by :mod:`skcross`.
"""
