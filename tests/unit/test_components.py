"""Connected components: the one helper (scipy.sparse.csgraph) that the target's body, the
removed chips and the finite-element bar's separation use."""

import numpy as np

from erosion.analysis.components import connected_components, graph_components, main_body


def test_each_item_is_labelled_with_the_smallest_item_of_its_component():
    # 0-3-5 and 1-4 linked (in any order and direction, with a repeated link and a loop), 2 and 6 alone
    i = np.array([5, 4, 3, 3, 6])
    j = np.array([3, 1, 0, 0, 6])
    np.testing.assert_array_equal(graph_components(7, i, j), [0, 1, 2, 0, 1, 0, 6])
    np.testing.assert_array_equal(graph_components(3, [], []), [0, 1, 2])


def test_nodes_within_the_radius_form_one_body_and_a_gap_splits_it():
    x = np.array([[0.0, 1.0, 2.0, 4.5, 5.5], [0.0, 0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(connected_components(x, 1.5), [0, 0, 0, 3, 3])
    # the body is the group that holds the fixed nodes (itype <= 0), not the larger one
    itype = np.array([1, 1, 1, 0, 1])
    np.testing.assert_array_equal(main_body(x, itype, 1.0), [False, False, False, True, True])
