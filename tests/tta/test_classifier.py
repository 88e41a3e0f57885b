"""The terrain classifier: eq. 18 on hand-made masks and against a brute-force count,
the modes, safe weight files (missing, corrupt, unsafe, mismatched), the shipped
network on held-back test images, a tiny training run and its resumption, and the
classifier labelling a Navcam map."""

from __future__ import annotations

import importlib
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.ndimage as ndi
from hypothesis import given, settings
from hypothesis import strategies as st

from marstta.core.classes import NUM_CLASSES, UNKNOWN_LABEL, TerrainClass
from marstta.envs.navcam_dataset import (
    DatasetFolderError,
    DatasetParams,
    has_smooth_sand,
    make_dataset,
    make_terrain,
)
from marstta.tta.classifier import (
    CLASSIFIER_MODES,
    LearnedClassifier,
    TerrainClassifier,
    class_iou,
    confusion_matrix,
    make_classifier,
    mean_iou,
)

torch = pytest.importorskip("torch")
from marstta.tta.segmentation import (  # noqa: E402
    SegNet,
    SegNetConfig,
    fuse_batch_norm,
    load_model,
    normalise,
    save_model,
)
from marstta.tta.training import (  # noqa: E402
    TrainParams,
    augment,
    class_weights,
    dataset_settings,
    draw_sample,
    images_by_class,
    reproduce_commands,
    soft_jaccard_loss,
    train,
    training_loss,
)

#: Test-split images (terrains the shipped network never saw), written by
#: ``scripts/eval_classifier.py --heldout``.
HELDOUT = Path(__file__).parent / "navcam_heldout.npz"
#: Pixel accuracy the shipped network must beat on them (labelling all soil scores 0.64).
HELDOUT_ACCURACY = 0.75
TINY = SegNetConfig(channels=(4, 8, 8, 8), dilations=(2,))


@pytest.fixture(scope="module")
def shipped() -> LearnedClassifier:
    torch.set_num_threads(1)
    return LearnedClassifier()


@pytest.fixture(scope="module")
def heldout() -> tuple[np.ndarray, np.ndarray]:
    with np.load(HELDOUT) as z:
        return z["images"], z["labels"]


# ---- eq. 18 -------------------------------------------------------------------------
def test_eq18_on_hand_made_masks():
    truth = np.array([[0, 0, 1, 1], [0, 0, 1, 1], [2, 2, 2, UNKNOWN_LABEL]], np.uint8)
    pred = np.array([[0, 1, 1, 1], [0, 0, 1, 2], [2, 0, 2, 4]], np.uint8)
    iou = class_iou(confusion_matrix(truth, pred))
    # soil TP 3 FP 1 FN 1; bedrock TP 3 FP 1 FN 1; rock TP 2 FP 1 FN 1; the sky
    # prediction sits on an unlabelled pixel and is ignored
    np.testing.assert_allclose(iou[:3], [3 / 5, 3 / 5, 2 / 4])
    assert np.isnan(iou[3:]).all()
    assert mean_iou(confusion_matrix(truth, pred)) == pytest.approx((0.6 + 0.6 + 0.5) / 3)
    assert mean_iou(confusion_matrix(truth, pred), [2]) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="neither"):
        mean_iou(confusion_matrix(truth, pred), [0, 8])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40), st.integers(2, NUM_CLASSES))
def test_confusion_matrix_matches_a_pixel_count(seed, n, classes):
    rng = np.random.default_rng(seed)
    truth = rng.integers(0, classes, n).astype(np.uint8)
    truth[rng.random(n) < 0.2] = UNKNOWN_LABEL
    pred = rng.integers(0, classes, n).astype(np.uint8)
    conf = confusion_matrix(truth, pred)
    ref = np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64)
    for t, p in zip(truth, pred, strict=True):
        if t != UNKNOWN_LABEL:
            ref[t, p] += 1
    np.testing.assert_array_equal(conf, ref)
    iou = class_iou(conf)
    for c in range(NUM_CLASSES):
        tp = ref[c, c]
        union = ref[c].sum() + ref[:, c].sum() - tp
        assert (np.isnan(iou[c]) if union == 0 else iou[c] == pytest.approx(tp / union))


def test_scores_reject_bad_input():
    with pytest.raises(ValueError, match="one shape"):
        confusion_matrix(np.zeros(3, np.uint8), np.zeros(4, np.uint8))
    with pytest.raises(ValueError, match="outside"):
        confusion_matrix(np.array([0, 9]), np.array([0, 0]))
    with pytest.raises(ValueError, match="integer"):
        confusion_matrix(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="square"):
        class_iou(np.zeros((2, 3)))


# ---- modes and the interface ----------------------------------------------------------
def test_modes():
    assert CLASSIFIER_MODES == ("learned", "oracle", "none")
    assert make_classifier("oracle") is None
    assert make_classifier("none") is None
    with pytest.raises(ValueError, match="mode"):
        make_classifier("hrnet")
    with pytest.raises(ValueError, match="weights"):
        make_classifier("none", weights="x.pt")


def test_import_of_marstta_tta_does_not_import_torch():
    code = "import sys, marstta.tta, marstta.tta.classifier; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


# ---- weight files -----------------------------------------------------------------------
def _tiny_files(tmp_path: Path) -> Path:
    torch.manual_seed(0)
    model = SegNet(TINY)
    model.train()
    with torch.no_grad():  # give the batch norms non-trivial statistics
        for _ in range(3):
            model(torch.randn(2, 3, 32, 32) * 2.0 + 0.5)
    model.eval()
    pt, _ = save_model(model, tmp_path / "tiny.pt", {"note": "test"})
    return pt


def test_round_trip_and_batch_norm_fusion(tmp_path):
    pt = _tiny_files(tmp_path)
    a, record = load_model(pt)
    b, _ = load_model(pt)
    assert record == {"note": "test"}
    x = torch.randn(1, 3, 48, 64)
    with torch.inference_mode():
        ref = a(x)
        fused = fuse_batch_norm(b)(x)
    assert ref.shape == (1, NUM_CLASSES, 48, 64)
    torch.testing.assert_close(fused, ref, rtol=1e-4, atol=1e-4)


class _NotWeights:
    """Pickled in place of a state_dict: ``weights_only`` loading must refuse it."""


@pytest.mark.parametrize("damage", ["missing_pt", "missing_json", "garbage", "truncated",
                                    "json", "config", "unsafe", "not_a_dict", "shapes",
                                    "nan"])
def test_bad_weight_files_raise_a_clear_error(tmp_path, damage):
    pt = _tiny_files(tmp_path)
    meta = pt.with_suffix(".json")
    if damage == "missing_pt":
        pt.unlink()
    elif damage == "missing_json":
        meta.unlink()
    elif damage == "garbage":
        pt.write_bytes(b"these are not weights" * 10)
    elif damage == "truncated":
        pt.write_bytes(pt.read_bytes()[: pt.stat().st_size // 2])
    elif damage == "json":
        meta.write_text(meta.read_text()[:20])
    elif damage == "config":
        meta.write_text('{"config": {"channels": [4, 8], "bogus": 1}}')
    elif damage == "unsafe":
        torch.save({"stem.0.0.weight": _NotWeights()}, pt)
    elif damage == "not_a_dict":
        torch.save([torch.zeros(3)], pt)
    elif damage == "shapes":
        meta.write_text(meta.read_text().replace('"channels": [\n   4,', '"channels": [\n   6,'))
    elif damage == "nan":
        state = torch.load(pt, weights_only=True)
        state["head.weight"][0, 0] = float("nan")
        torch.save(state, pt)
    with pytest.raises(ValueError, match=r"tiny\.(pt|json)"):
        load_model(pt)
    with pytest.raises(ValueError):
        LearnedClassifier(pt)


# ---- the shipped network -----------------------------------------------------------------
def test_shipped_weights_give_masks_of_the_right_shape_and_classes(shipped):
    assert isinstance(shipped, TerrainClassifier)
    trained = set(shipped.config.trained_classes)
    assert TerrainClass.SOIL in trained and TerrainClass.ROCK in trained
    rng = np.random.default_rng(3)
    for shape in ((512, 512), (256, 256), (200, 300), (33, 47)):
        img = rng.integers(0, 256, (*shape, 3), dtype=np.uint8)
        labels = shipped(img)
        assert labels.shape == shape and labels.dtype == np.uint8
        assert set(np.unique(labels).tolist()) <= trained


def test_mirror_averaging_makes_labels_mirror_with_the_image(shipped, heldout):
    single = LearnedClassifier(mirror=False)
    images = [heldout[0][0], np.ascontiguousarray(heldout[0][1][:200, :230])]  # padded too
    for img in images:
        flipped = np.ascontiguousarray(img[:, ::-1])
        np.testing.assert_array_equal(shipped(flipped), shipped(img)[:, ::-1])
        # one pass alone is not mirror-symmetric, so the test above can fail
        assert (single(flipped) != single(img)[:, ::-1]).any()
        s = single.scores(img) + single.scores(flipped)[:, :, ::-1]
        np.testing.assert_allclose(shipped.scores(img), 0.5 * s, rtol=1e-4, atol=1e-4)


def test_shipped_classifier_rejects_bad_images(shipped):
    with pytest.raises(ValueError, match="uint8"):
        shipped(np.zeros((64, 64, 3), np.float32))
    with pytest.raises(ValueError, match="uint8"):
        shipped(np.zeros((64, 64), np.uint8))
    with pytest.raises(ValueError, match="16 x 16"):
        shipped(np.zeros((8, 64, 3), np.uint8))


def test_shipped_network_beats_the_accuracy_threshold_on_held_back_images(shipped, heldout):
    images, truth = heldout
    pred = np.stack([shipped(img) for img in images])
    known = truth != UNKNOWN_LABEL
    accuracy = float((pred[known] == truth[known]).mean())
    assert accuracy > HELDOUT_ACCURACY
    # twice the resolution (a 512 Navcam frame) gives the same classes, 2 x 2 each
    big = np.repeat(np.repeat(images[0], 2, axis=0), 2, axis=1)
    big_pred = shipped(big)
    assert float((big_pred[::2, ::2] == pred[0]).mean()) > 0.95


# ---- training ---------------------------------------------------------------------------
def test_dataset_splits_by_terrain_and_resumes(tmp_path):
    params = DatasetParams(image_px=64, terrain_size_m=8.0)
    make_dataset(tmp_path, params, n_terrains=2, n_images=2, progress=False)
    shards = sorted(tmp_path.glob("*.npz"))
    assert [p.name for p in shards] == ["test_60000.npz", "val_60001.npz"]
    for p in shards:
        with np.load(p) as z:
            assert z["images"].shape == (2, 64, 64, 3) and z["images"].dtype == np.uint8
            labels = z["labels"]
            assert labels.shape == (2, 64, 64)
            assert set(np.unique(labels).tolist()) <= set(range(NUM_CLASSES)) | {UNKNOWN_LABEL}
            assert (labels == TerrainClass.SOIL).any()
    stamps = [p.stat().st_mtime_ns for p in shards]
    make_dataset(tmp_path, params, n_terrains=2, n_images=2, progress=False)  # shards kept
    assert [p.stat().st_mtime_ns for p in shards] == stamps
    with pytest.raises(DatasetFolderError, match="other settings"):  # no mixing of recipes
        make_dataset(tmp_path, replace(params, smooth_sand_fraction=1.0), n_terrains=2,
                     n_images=2, progress=False)
    assert [p.stat().st_mtime_ns for p in shards] == stamps
    assert dataset_settings(tmp_path)["smooth_sand"] == 0.3
    (tmp_path / "dataset.json").write_text("{not json")
    with pytest.raises(DatasetFolderError, match="corrupt"):
        make_dataset(tmp_path, params, n_terrains=2, n_images=2, progress=False)
    with pytest.raises(ValueError, match="corrupt"):
        dataset_settings(tmp_path)


def test_smooth_sand_terrains_differ_only_in_the_sand_surface():
    rough = DatasetParams(smooth_sand_fraction=0.0, terrain_size_m=12.0)
    smooth = DatasetParams(smooth_sand_fraction=1.0, terrain_size_m=12.0)
    shares = np.mean([has_smooth_sand(s, DatasetParams()) for s in range(2000)])
    assert abs(shares - DatasetParams().smooth_sand_fraction) < 0.04
    seed = next(s for s in range(100) if has_smooth_sand(s, DatasetParams()))
    a, _ = make_terrain(3, seed, rough, np.random.default_rng(0))  # sand_field
    b, _ = make_terrain(3, seed, smooth, np.random.default_rng(0))
    np.testing.assert_array_equal(a.labels, b.labels)
    sand = a.labels == TerrainClass.SAND
    assert sand.sum() > 1000
    changed = a.height != b.height
    near_sand_m = ndi.distance_transform_edt(~sand) * a.resolution
    # only the sand surface changed: it covers the patches' square-dilated margin and
    # blend zone (1.3 m from the labelled sand at the corners here), not the far ground
    far = near_sand_m > 1.5
    assert changed[sand].mean() > 0.9 and far.mean() > 0.2 and not changed[far].any()

    def roughness(t):  # RMS of the height minus its 11-cell box mean, over the sand
        z = t.height.astype(np.float64)
        return float(np.sqrt(np.mean((z - ndi.uniform_filter(z, 11))[sand] ** 2)))
    assert roughness(b) < 0.3 * roughness(a)  # no dunes, no ripples


def _tiny_params(steps: int):
    return TrainParams(steps=steps, batch=2, crop_px=64, lr=2e-2, warmup_steps=2,
                       val_every=steps // 2, checkpoint_every=steps // 2, model=TINY)


def test_tiny_training_run_lowers_the_loss(tmp_path, heldout):
    torch.set_num_threads(1)
    images, labels = heldout
    data = (images[:4], labels[:4])
    p = _tiny_params(60)
    records = train(data, data, tmp_path, p, progress=False)
    assert len(records) == 2 and np.isfinite(records[1]["val_miou"])
    model, rec = load_model(tmp_path / "best.pt")  # the best network was saved and loads
    assert rec["val_miou"] == max(r["val_miou"] for r in records)
    assert (tmp_path / "log.jsonl").read_text().count("\n") == 2
    torch.manual_seed(p.seed)
    untrained = SegNet(TINY).eval()  # the network train() started from
    x = normalise(torch.from_numpy(data[0]).permute(0, 3, 1, 2), TINY)
    y = torch.from_numpy(data[1]).long()
    weights = torch.from_numpy(class_weights(data[1], p.class_weight_power))
    with torch.inference_mode():
        before = float(training_loss(untrained(x), y, weights, p))
        after = float(training_loss(model(x), y, weights, p))
    assert after < 0.9 * before


def test_resumed_training_equals_an_uninterrupted_run(tmp_path, heldout):
    torch.set_num_threads(1)
    images, labels = heldout
    data = (images[:2], labels[:2])
    p = _tiny_params(8)
    train(data, data, tmp_path / "whole", p, progress=False)
    train(data, data, tmp_path / "parts", p, stop_step=4, progress=False)
    train(data, data, tmp_path / "parts", p, resume=True, progress=False)
    whole = torch.load(tmp_path / "whole" / "state.pt", weights_only=True)
    parts = torch.load(tmp_path / "parts" / "state.pt", weights_only=True)
    assert whole["step"] == parts["step"] == 8
    for k, v in whole["model"].items():
        torch.testing.assert_close(parts["model"][k], v, rtol=0, atol=0)


def test_fine_tuning_starts_from_the_saved_network_and_keeps_its_record(tmp_path, heldout):
    torch.set_num_threads(1)
    images, labels = heldout
    data = (images[:2], labels[:2])
    train(data, data, tmp_path / "first", _tiny_params(4), progress=False,
          data={"folder": "a"})
    first, first_record = load_model(tmp_path / "first" / "best.pt")
    init = str(tmp_path / "first" / "best.pt")
    p = replace(_tiny_params(4), init=init, seed=5)
    train(data, data, tmp_path / "zero", p, stop_step=0, progress=False)
    start = torch.load(tmp_path / "zero" / "state.pt", weights_only=True)["model"]
    for k, v in first.state_dict().items():  # no step taken: the saved network itself
        torch.testing.assert_close(start[k], v, rtol=0, atol=0)
    train(data, data, tmp_path / "second", p, progress=False, data={"folder": "b"})
    _, record = load_model(tmp_path / "second" / "best.pt")
    assert record["train"]["init"] == init and record["data"] == {"folder": "b"}
    assert record["init_record"] == first_record and first_record["data"] == {"folder": "a"}
    other = replace(p, model=SegNetConfig(channels=(4, 8, 8, 16), dilations=(2,)))
    with pytest.raises(ValueError, match="same architecture"):
        train(data, data, tmp_path / "third", other, progress=False)


def test_evaluation_writes_the_whole_chain_of_runs_to_reproduce():
    # settings at these defaults are left out of the data set commands
    defaults = {"size": 256, "terrain_size_m": 24.0, "seed": 60000}
    first = {"train": {"steps": 20000, "batch": 6, "crop_px": 192, "lr": 0.003,
                       "jaccard_weight": 1.0, "focus_fraction": 0.5, "init": None},
             "data": {"folder": "data/a", "terrains": 160, "images": 25, "size": 256,
                      "terrain_size_m": 24.0, "seed": 60000, "smooth_sand": 0.0}}
    second = {"train": {**first["train"], "steps": 4000, "lr": 0.001,
                        "init": "data/runs/one/best.pt"},
              "data": {**first["data"], "folder": "data/b", "smooth_sand": 0.3},
              "init_record": first}
    lines = reproduce_commands(second, "data/runs/two", {"folder": "unused"}, defaults)
    assert lines == [
        "python scripts/make_navcam_dataset.py data/a --terrains 160 --images 25 "
        "--smooth-sand 0.0",
        "python scripts/train_classifier.py data/a --out data/runs/one --steps 20000 "
        "--batch 6 --crop 192 --lr 0.003 --jaccard 1.0 --focus 0.5 --threads 1"
        "  # --resume goes on",
        "python scripts/make_navcam_dataset.py data/b --terrains 160 --images 25 "
        "--smooth-sand 0.3",
        "python scripts/train_classifier.py data/b --out data/runs/two --steps 4000 "
        "--batch 6 --crop 192 --lr 0.001 --jaccard 1.0 --focus 0.5 "
        "--init data/runs/one/best.pt --threads 1  # --resume goes on"]
    # a record from before data sets were recorded falls back to the given folder
    assert reproduce_commands({"train": first["train"]}, "r", {
        "folder": "data/c", "terrains": 8, "images": 2}, defaults)[0] == \
        "python scripts/make_navcam_dataset.py data/c --terrains 8 --images 2"


def test_augmentation_keeps_image_and_mask_aligned():
    # a mask that is a function of the pixel colour: every augmented pixel must agree
    rng = np.random.default_rng(0)
    labels = np.zeros((64, 64), np.uint8)
    labels[:, 32:] = 1
    image = np.where(labels[..., None] == 1, 250, 5).astype(np.uint8).repeat(3, axis=2)
    p = TrainParams(crop_px=48, scale=(0.5, 1.5), brightness=0.0, contrast=0.0,
                    saturation=0.0, channel_gain=0.0)
    for _ in range(10):
        x, y = augment(image, labels, p, rng)
        assert x.shape == (3, 48, 48) and y.shape == (48, 48)
        known = y != UNKNOWN_LABEL
        bright = x[0] > 0.5
        # bilinear blending touches one pixel either side of the edge
        agree = (bright == (y == 1))[known].float().mean()
        assert agree > 0.9


def test_focused_crops_hold_their_class():
    rng = np.random.default_rng(3)
    labels = np.zeros((3, 96, 96), np.uint8)
    labels[0, 70:73, 10:13] = TerrainClass.HOLE  # a 3 x 3 hole in one image only
    labels[1, :, 50:] = TerrainClass.SAND
    image = np.full((96, 96, 3), 128, np.uint8)
    by_class = images_by_class(labels)
    assert {c: v.tolist() for c, v in by_class.items()} == {
        TerrainClass.SOIL: [0, 1, 2], TerrainClass.SAND: [1], TerrainClass.HOLE: [0]}
    p = TrainParams(crop_px=32, scale=(0.5, 1.5), focus_fraction=1.0)
    drawn = []
    for _ in range(300):
        i, anchor = draw_sample(labels, by_class, p, rng)
        cls = labels[i][anchor]
        drawn.append(int(cls))
        _, y = augment(image, labels[i], p, rng, anchor)
        assert (y == int(cls)).any()  # the anchored class is inside the crop
    counts = np.bincount(drawn, minlength=NUM_CLASSES)
    # classes drawn uniformly: ~100 each, though the hole covers 9 of 27,648 pixels
    assert counts[[TerrainClass.SOIL, TerrainClass.SAND, TerrainClass.HOLE]].min() > 70
    none = TrainParams(focus_fraction=0.0)
    assert all(draw_sample(labels, by_class, none, rng)[1] is None for _ in range(20))


def test_soft_jaccard_loss_is_one_minus_the_soft_iou():
    target = torch.tensor([[[0, 0, 1, UNKNOWN_LABEL]]])  # (1, 1, 4)
    p1 = torch.tensor([0.2, 0.6, 0.9, 0.5])  # softmax probability of class 1 per pixel
    logits = torch.zeros(1, NUM_CLASSES, 1, 4)
    logits[0, 1, 0] = torch.log(p1)
    logits[0, 0, 0] = torch.log(1.0 - p1)
    logits[0, 2:] = -1e9  # other classes have probability 0
    # class 0 over the 3 labelled pixels: inter 0.8 + 0.4, union (0.8+0.4+0.1) + 2 - inter
    iou0 = 1.2 / (1.3 + 2 - 1.2)
    iou1 = 0.9 / (1.7 + 1 - 0.9)
    loss = soft_jaccard_loss(logits, target)
    assert float(loss) == pytest.approx(1.0 - (iou0 + iou1) / 2, rel=1e-5)
    confident = torch.full((1, NUM_CLASSES, 1, 4), -30.0)
    confident[0, 0, 0, :2] = confident[0, 1, 0, 2] = 30.0
    assert float(soft_jaccard_loss(confident, target)) < 1e-6
    assert float(soft_jaccard_loss(logits, torch.full_like(target, UNKNOWN_LABEL))) == 0.0


# ---- integration: the classifier labels the Navcam map --------------------------------
def test_learned_labels_reach_the_navcam_map(shipped):
    from marstta.core.rover import RoverSpec
    from marstta.envs import SceneSettings, build_scene, generate_terrain, terrain_texture
    from marstta.envs.navcam import NavcamParams, set_rover_pose
    from marstta.envs.navcam_mapper import NavcamMapper, NavcamMapperParams

    mujoco = importlib.import_module("mujoco")  # after marstta.envs: it picks the GL backend

    terrain = generate_terrain(7, 12.0, 0.05, "medium")
    scene = build_scene(terrain, SceneSettings(offscreen_size=256),
                        terrain_texture(terrain, texel_size_m=0.02))
    data = mujoco.MjData(scene.model)
    mapper = NavcamMapper(scene.model, data, scene.physics_terrain,
                          NavcamMapperParams(navcam=NavcamParams(256, 256)),
                          np.random.default_rng(0))
    try:
        ground = float(scene.physics_terrain.height_at(np.array([6.0, 6.0])))
        set_rover_pose(scene.model, data, np.array([6.0, 6.0, ground + RoverSpec().ride_height_m]),
                       0.3)
        grid = mapper.update(labeller=shipped)
    finally:
        mapper.close()
    measured = grid["count"] > 0
    assert measured.sum() > 200
    rows, cols = np.nonzero(measured)
    centres = np.stack([grid.origin[0] + (cols + 0.5) * grid.resolution,
                        grid.origin[1] + (rows + 0.5) * grid.resolution], axis=1)
    truth = terrain.label_at(centres)
    mapped = grid["label"][measured]
    assert (mapped != UNKNOWN_LABEL).all()
    assert float((mapped.astype(np.uint8) == truth).mean()) > 0.7
