from shipid.imo import assess, standard_manoeuvres


def test_standard_manoeuvres_cover_both_sides(mariner):
    labels = [m.label for m in standard_manoeuvres(mariner)]
    assert labels == [
        "turning_35_port",
        "turning_35_starboard",
        "zigzag_10_10_port",
        "zigzag_10_10_starboard",
        "zigzag_20_20_port",
        "zigzag_20_20_starboard",
    ]


def test_mariner_assessment_fails_only_the_tactical_diameter(mariner):
    results = assess(mariner)
    failed = {(a.manoeuvre, a.criterion.name) for a in results if a.criterion.passed is False}
    assert failed == {
        ("turning_35_port", "tactical_diameter"),
        ("turning_35_starboard", "tactical_diameter"),
    }
    assert all(a.criterion.passed is not None for a in results)
    assert len(results) == 12
