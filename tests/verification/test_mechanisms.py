"""The mechanism classifier on cases built to show each mechanism (docs/mechanisms.md).

Coarse (0.2 mm nodes under a 5.46 mm particle), about 10-25 s each.
"""

import pytest

from erosion.analysis import measures as analysis
from erosion import case
from erosion.impact import driver as impact

BUILT = {
    # the paper's validation case at this coarse spacing: backward rotation, but the copper, carrying
    # its rate hardening, is pushed into lips and no chip comes off (measured: omega 3,749 rad/s, no
    # removed mass)
    "ploughing": {},
    # rake -15 deg, the centroid ahead of the corner: forward rotation, a lip pushed ahead
    "cutting-I": {"particle.shape": "square", "impact.orientation_deg": 30.0, "impact.angle_deg": 30.0,
                  "impact.speed": 100.0},
    # the rhombus at rake +25 deg, 30 deg and 150 m/s: backward rotation, a chip machined off
    # (measured: 12.9 mg, parted by numerical separation: the case has no failure model)
    "cutting-II": {"impact.orientation_deg": 55.0, "impact.angle_deg": 30.0, "impact.speed": 150.0},
    # a steep impact of the rhombus: backward rotation levers the particle back against its travel
    "prying-off": {"impact.orientation_deg": 40.0, "impact.angle_deg": 75.0},
}


@pytest.mark.slow
@pytest.mark.parametrize("mechanism", list(BUILT))
def test_built_case_shows_its_mechanism(tmp_path, mechanism):
    c = case.load("default")
    for k, v in {"target.spacing_mm": 0.2, "output.gif": False, **BUILT[mechanism]}.items():
        c = case.apply_set(c, k, v)
    s = impact.setup(c)
    r = impact.ImpactRun(s, tmp_path, quiet=True).run()
    res = analysis.impact_summary(s, r.frames, r.history())
    backward = res["rebound_omega"] > 0
    # no failure model: nothing is removed, a chip leaves only by the separation of intact nodes
    assert res["removed_mass"] == 0 and res["chip_mass"] == 0
    if mechanism == "ploughing":
        assert res["separated_chip_mass"] == 0 and res["crater_depth"] > 0 and res["lip_front"] > 0
    elif mechanism == "cutting-I":
        assert not backward
        assert res["lip_front"] > res["crater_depth"] / 3
    elif mechanism == "cutting-II":
        assert s.descriptors.rake_deg > 0
        assert backward and res["separated_chip_mass"] > 0
    else:
        assert backward and res["rebound_angle_deg"] > 90
    assert res["mechanism"] == mechanism
