"""Visual check of the arm in meshcat: ``pantomime view`` (docs/viewer.md).

``scene.ArmScene`` draws an arm; ``server.start_server`` runs meshcat on 127.0.0.1 only;
``calibration`` reads calibration poses with measured and fitted muscle lengths.
"""
