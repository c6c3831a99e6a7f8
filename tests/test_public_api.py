import pantomime


def test_every_exported_name_exists():
    for name in pantomime.__all__:
        assert hasattr(pantomime, name), name
    assert pantomime.__all__ == sorted(pantomime.__all__)
    assert pantomime.__version__
