"""`lostmetric.formats`: classified-path CSV and area-graph JSON at the edges of what they
accept (bounds, equal times, header case, label types, unit conversion) and the exact place and
wording of what they refuse."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lostmetric.errors import InputError, InputWarning
from lostmetric.formats import (
    area_graph_from_json,
    read_path_csv,
    starmaze_graph,
    write_path_csv,
)
from lostmetric.inference_map import MAX_COORDINATE_M


def _csv(tmp_path, text: str, name: str = "p.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _refusal(path) -> str:
    with pytest.raises(InputError) as info:
        read_path_csv(path)
    return str(info.value)


# ------------------------------------------------------------------------------ path CSV
def test_the_header_is_read_without_regard_to_case_and_spaces(tmp_path):
    path = _csv(tmp_path, " T ,X,y,Theta,CLASS\n0,1.5,2,0.25,3\n")
    p = read_path_csv(path)
    np.testing.assert_array_equal(p.xy, [[1.5, 2.0]])
    assert p.theta.tolist() == [0.25] and p.labels == [3]


def test_equal_times_are_accepted_and_a_step_back_is_refused(tmp_path):
    """t is non-decreasing: a robot standing still logs one time twice."""
    p = read_path_csv(_csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,1\n1,1,0,0,1\n1,2,0,0,2\n"))
    assert p.t.tolist() == [0.0, 1.0, 1.0]
    path = _csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,1\n1,1,0,0,1\n0.5,2,0,0,2\n", "b.csv")
    assert _refusal(path) == f"{path}: line 4: t goes backwards (0.5 after 1.0)"


def test_the_coordinate_bound_is_inclusive_and_the_message_names_x_and_y(tmp_path):
    bound = MAX_COORDINATE_M
    ok = _csv(tmp_path, f"t,x,y,theta,class\n0,{bound!r},{-bound!r},0,1\n")
    np.testing.assert_array_equal(read_path_csv(ok).xy, [[bound, -bound]])
    over = _csv(tmp_path, f"t,x,y,theta,class\n0,0,0,0,1\n1,3,{bound * 1.5!r},0,1\n", "o.csv")
    assert _refusal(over) == f"{over}: line 3: location (3, 1.5e+07) lies beyond ±1e+07 m"


def test_integer_labels_are_python_ints(tmp_path):
    labels = read_path_csv(_csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,4\n1,1,0,0,-2\n")).labels
    assert labels == [4, -2] and [type(v) for v in labels] == [int, int]


def test_labels_stay_texts_when_one_is_not_an_integer(tmp_path):
    labels = read_path_csv(_csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,4\n1,1,0,0,b\n")).labels
    assert labels == ["4", "b"]


def test_a_row_with_a_trailing_empty_field_is_accepted_a_filled_one_refused(tmp_path):
    p = read_path_csv(_csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,1,\n"))
    assert p.labels == [1]
    path = _csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,1,,9\n", "b.csv")
    assert _refusal(path) == f"{path}: line 2: 7 fields, expected 5"
    path = _csv(tmp_path, "t,x,y,theta,class\n0,0,0,0,1\n1,1,0,0,1,9\n", "c.csv")
    assert _refusal(path) == f"{path}: line 3: 6 fields, expected 5"


def test_a_bad_byte_after_a_byte_order_mark_is_placed_in_the_file(tmp_path):
    """The offset counts the 3 bytes of the mark, and the line is 1-based."""
    path = tmp_path / "p.csv"
    path.write_bytes(b"\xef\xbb\xbft,x,y,theta,class\n0,0,0,0,\xff\n")
    assert _refusal(path) == f"{path}: not a UTF-8 text file (byte 29 (0xff), line 2)"
    path.write_bytes(b"t,x,y,theta,class\n0,0,0,0,1\n1,1,0,0,\xfe\n")
    assert _refusal(path) == f"{path}: not a UTF-8 text file (byte 36 (0xfe), line 3)"


def test_a_written_path_reads_back_to_the_microunit(tmp_path):
    t = np.array([0.0, 0.5, 1.25])
    xy = np.array([[1.234567, -7.654321], [0.000001, 2.5], [-3.333333, 4.444444]])
    theta = np.array([0.1, -3.141592, 3.141592])
    write_path_csv(tmp_path / "w.csv", t, xy, theta, [1, "b", 3])
    assert (tmp_path / "w.csv").read_text().splitlines()[:2] == [
        "t,x,y,theta,class",
        "0.000000,1.234567,-7.654321,0.100000,1",
    ]
    p = read_path_csv(tmp_path / "w.csv")
    np.testing.assert_array_equal(p.t, t)
    np.testing.assert_array_equal(p.xy, xy)
    np.testing.assert_array_equal(p.theta, theta)
    assert p.labels == ["1", "b", "3"]


# --------------------------------------------------------------------------- area graphs
def _areas(*sizes, classes=None):
    classes = classes or [k % 2 for k in range(len(sizes))]
    pairs = enumerate(zip(sizes, classes, strict=True))
    return [{"id": f"a{k}", "class": c, "size": s} for k, (s, c) in pairs]


def test_sizes_in_m2_are_divided_by_the_robot_area():
    g = area_graph_from_json({"unit": "m2", "areas": _areas(1.6, 0.4), "edges": []}, "g", 0.8)
    np.testing.assert_allclose(g.sizes, [2.0, 0.5])
    g = area_graph_from_json({"areas": _areas(1.6, 0.4), "edges": []}, "g", 0.8)
    np.testing.assert_allclose(g.sizes, [1.6, 0.4])


def test_a_zero_size_is_accepted_a_negative_one_refused():
    g = area_graph_from_json({"areas": _areas(0, 1), "edges": [["a0", "a1"]]})
    assert g.sizes.tolist() == [0.0, 1.0]
    with pytest.raises(InputError) as info:
        area_graph_from_json({"areas": _areas(1, -0.5), "edges": []}, "g.json")
    assert str(info.value) == "g.json: areas[1]: size must not be negative, got -0.5"


def test_classes_keep_their_json_type():
    """1 and "1" are two classes, as two different values in the file."""
    g = area_graph_from_json({"areas": _areas(1, 1, 1, classes=[1, "1", 1]), "edges": []})
    assert g.class_values == [1, "1"] and g.codes.tolist() == [0, 1, 0]


def test_one_area_without_edges_draws_no_warning_two_do():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = area_graph_from_json({"areas": _areas(1)}, "one.json")
    assert g.n_areas == 1
    with pytest.warns(InputWarning, match=r"two.json: no 'edges'"):
        area_graph_from_json({"areas": _areas(1, 2)}, "two.json")


def test_an_area_cannot_neighbour_itself():
    with pytest.raises(InputError) as info:
        area_graph_from_json({"areas": _areas(1, 1), "edges": [["a0", "a1"], ["a1", "a1"]]}, "g")
    assert str(info.value) == "g: edges[1]: an area cannot neighbour itself ('a1')"


def test_edges_join_the_areas_named():
    doc = {"areas": _areas(1, 1, 1), "edges": [["a2", "a0"], ["a1", "a2"]]}
    g = area_graph_from_json(doc)
    assert g.adjacency == [[2], [2], [0, 1]] and g.ids == ["a0", "a1", "a2"]


def test_a_starmaze_of_one_arm():
    g = starmaze_graph(1)
    assert g.ids == ["centre", "arm1"] and g.edges.tolist() == [[0, 1]]
    g = starmaze_graph(3, centre_size=2.0, arm_size=0.5)
    assert g.sizes.tolist() == [2.0, 0.5, 0.5, 0.5]
    assert g.adjacency == [[1, 2, 3], [0], [0], [0]]
    with pytest.raises(InputError, match="at least one arm, got 0"):
        starmaze_graph(0)
