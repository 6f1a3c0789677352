"""Deployment of a fitted pipeline: the compiled numpy predictor, ONNX export, and
predicting pose files to a states file.

Its public names are also re-exported by :mod:`skcross`.
"""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_compiled": ["CompiledPipeline", "compile_pipeline"],
        "_onnx": ["export_onnx"],
        "_predict_to_file": ["predict_to_file"],
    },
)

__all__ = ["CompiledPipeline", "compile_pipeline", "export_onnx", "predict_to_file"]
