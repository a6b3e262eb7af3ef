"""The contact's search on a graded target finds every node within its contact distance.

The core searches each boundary point within the largest h of the nodes near the particle
(not the coarsest level's). This checks the nodes it puts in contact in the first step
against a direct search over all nodes and all boundary points, with the particle pressed
into a target whose fine zone is narrower than the particle, so that nodes of several
levels (several h) are in reach."""

import numpy as np

from erosion import case
from erosion.geometry import polygon as geometry
from erosion.impact import driver
from erosion.model import solid

B = solid.BODY


def test_the_first_contacts_are_those_of_a_direct_search():
    c = case.load("study")
    for k, v in {"target.spacing_mm": 0.01, "target.length_mm": 1.0, "target.depth_mm": 0.3,
                 "impact.x_mm": -0.1, "target.fine_from_mm": -0.15, "target.fine_to_mm": -0.1,
                 "target.fine_depth_mm": 0.03, "numerics.skip_flight": False, "output.gif": False}.items():
        c = case.apply_set(c, k, v)
    s = driver.setup(c)
    st, body = s.state, s.body
    # press the particle 40 um into the surface: its outline then crosses fine and coarse cells
    pts = geometry.pose(body.points.T, body.state[B.xc], body.state[B.yc], body.state[B.theta])
    body.state[B.yc] -= pts[:, 1].min() - (float(st.x[1].max()) - 4e-5)
    pts = geometry.pose(body.points.T, body.state[B.xc], body.state[B.yc], body.state[B.theta])
    reach = body.range * 0.5 * (st.h + body.h)  # node i touches point k within range (h_i + hb) / 2
    dist = np.linalg.norm(st.x.T[:, None, :] - pts[None, :, :], axis=2)
    expected = np.nonzero((dist < reach[:, None]).any(axis=1))[0]
    assert np.unique(np.round(st.h[expected] / st.h.min(), 6)).size >= 2  # more than one level in reach
    # and some of them only within a search radius set by a coarser h than the finest
    fine_only = body.range * 0.5 * (st.h.min() + body.h)
    assert np.any(dist[expected].min(axis=1) >= fine_only)
    solid.advance(s.cfg, st, 1, body=body, box=s.box)
    got = np.nonzero(st.tcon[0] >= 0.0)[0]
    assert np.array_equal(got, expected)
