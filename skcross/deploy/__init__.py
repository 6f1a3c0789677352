"""Deployment of a fitted pipeline: the compiled numpy predictor and ONNX export.

Private modules; their public names are re-exported by :mod:`skcross`.
"""
