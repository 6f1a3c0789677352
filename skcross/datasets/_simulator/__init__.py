"""The synthetic pose simulator (private; its public names are re-exported by
:mod:`skcross.datasets`): body (``_skeleton``), gait and standing (``_motion``),
camera (``_camera``), scene (``_render``), pose-estimator errors
(``_estimator_noise``), and the two generators, :func:`make_crossing_poses` /
:func:`load_synthetic` (``_synthetic``) and :func:`make_crossing_sequences`
(``_sequences``)."""
