"""Scan fitting through the module: an expression of the model comes back, the same bytes twice, the
neutral fit of James, furrow's coarse mask, and clear errors."""
import json

import numpy as np
import pytest

import furrow
from conftest import data_path

ICT = "ict-facekit/FaceXModel"


@pytest.fixture(scope="module")
def ict():
    model = furrow.read_face_model(str(data_path(ICT)))
    landmarks = json.loads(data_path(ICT + "/vertex_indices.json").read_text())["idx_to_landmark_verts"]
    return model, np.array(landmarks, dtype=np.int32)


def model_expression_scan(model, landmarks):
    """A neutral of the model and one of its expressions as a scan in mm, turned and moved."""
    beta = np.zeros(model.identity_count(), dtype=np.float32)
    beta[1] = 0.8
    neutral = model.evaluate(beta, np.zeros(model.expression_count(), dtype=np.float32))
    w = np.zeros(model.expression_count(), dtype=np.float32)
    for name, value in {"browInnerUp_L": 0.9, "browInnerUp_R": 0.8, "mouthSmile_L": 0.7, "jawOpen": 0.2}.items():
        w[model.find_expression(name)] = value
    truth = model.evaluate(beta, w)
    c, s = np.cos(0.2), np.sin(0.2)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    to_scan = lambda p: (10.0 * p.astype(np.float64) @ rot.T + np.array([5.0, -200.0, 40.0]))
    # The face's skin (M_Face) only, as a scanner sees a face.
    mean = model.mean
    skin = mean.material_names.index("M_Face")
    offsets, corners = np.asarray(mean.face_offsets), np.asarray(mean.face_vertices)
    keep = np.flatnonzero(np.asarray(mean.face_materials) == skin)
    sizes = offsets[keep + 1] - offsets[keep]
    used = np.concatenate([corners[offsets[f]:offsets[f + 1]] for f in keep])
    vertices, remapped = np.unique(used, return_inverse=True)
    scan = furrow.Mesh(to_scan(truth[vertices]).astype(np.float32), np.concatenate([[0], np.cumsum(sizes)]), remapped)
    return neutral, w, truth, scan, to_scan(truth[landmarks])


def test_an_expression_of_the_model_comes_back_the_same_twice(ict):
    model, landmarks = ict
    neutral, w, truth, scan, lm = model_expression_scan(model, landmarks)
    o = furrow.ExpressionFitOptions()
    o.scale = 0.1
    r = furrow.fit_expression_scan(model, neutral, landmarks, scan, lm, o)
    assert r.expression.dtype == np.float32 and r.expression.shape == (model.expression_count(),)
    assert np.abs(r.expression - w).max() < 0.03
    assert r.positions.shape == (model.vertex_count(), 3)
    assert r.distance_after["mean"] < 0.005
    assert r.scan_to_model["scale"] == pytest.approx(0.1)
    assert r.tension_sensitivity["count"] > 1000
    again = furrow.fit_expression_scan(model, neutral, landmarks, scan, lm, o)
    np.testing.assert_array_equal(again.positions, r.positions)
    np.testing.assert_array_equal(again.expression, r.expression)


def test_james_neutral_fit_and_its_offsets(ict):
    model, landmarks = ict
    scan = furrow.read_obj(str(data_path("james-menpo3d/james.obj")))
    lm = furrow.parse_scan_landmarks(data_path("james-menpo3d/james.ljson").read_text(), "james.ljson")
    assert lm.shape == (68, 3)
    fit = furrow.fit_scan(model, landmarks, scan, lm, stiffness=[20, 5, 2], iterations_per_step=2,
                          identity_iterations=3)
    mm = 1.0 / fit.scan_to_model["scale"]
    assert fit.distance_after["mean"] * mm < 1.0
    assert fit.positions.shape == (model.vertex_count(), 3)
    offsets = furrow.neutral_scan_offsets(model, fit)
    assert offsets.shape == (model.vertex_count(),) and np.abs(offsets).max() <= 0.5
    assert np.abs(offsets).mean() > 0  # James's scan carries detail the fit leaves out
    o = furrow.ExpressionFitOptions()
    o.neutral_offsets = offsets
    o.neutral_scan_landmarks = fit.scan_landmarks
    np.testing.assert_array_equal(o.neutral_offsets, offsets)


def test_expression_area_is_the_face_and_the_neck(ict):
    model, landmarks = ict
    area = furrow.expression_area(model.mean, landmarks, ["M_Face"], ["M_BackHead"])
    assert area.dtype == np.float32 and area.shape == (model.vertex_count(),)
    assert (area[landmarks[17:]] > 0.99).all()
    crown = int(np.argmax(model.mean.positions[:, 1]))
    assert area[crown] == 0


def test_bad_input_names_the_problem(ict):
    model, landmarks = ict
    neutral, _, _, scan, lm = model_expression_scan(model, landmarks)
    with pytest.raises(ValueError, match="landmarks: expected 68 points"):
        furrow.fit_expression_scan(model, neutral, landmarks, scan, lm[:12])
    with pytest.raises(ValueError, match="neutral"):
        furrow.fit_expression_scan(model, neutral[:10], landmarks, scan, lm)
    with pytest.raises(ValueError, match="scan_landmarks: expected a float array of shape"):
        furrow.fit_expression_scan(model, neutral, landmarks, scan, lm[:, :2])
