"""Estimators on poses: the paper's MLP classifier and Fang & Lopez's features.

Private modules; their public names are re-exported by :mod:`skcross`.
"""
