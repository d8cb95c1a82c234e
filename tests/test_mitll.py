"""MIT LL encounter models: the reader against the file layout, the sampler against the model's counts."""

import codecs
import math

import numpy as np
import pytest

from losca.mitll import ModelFileError, builtin_model_names, load_model, parse_model, sample_tracks
from losca.mitll.tracks import FOOT_PER_MINUTE, KNOT, sample_initial
from losca.seeds import generator
from tests.paths import DATA

GLIDER = DATA / "mitll" / "glider_v1.txt"

TOTALS = {"fwse": (183145, 74480), "fwme": (183145, 74480), "rotorcraft": (183145, 74480), "uncor": (146516, 74480), GLIDER: (9156, 51744)}
"""Numbers in N_initial and N_transition of each file (counted independently of the reader)."""


@pytest.mark.parametrize("name", [*builtin_model_names(), GLIDER])
def test_every_count_table_matches_its_parents(name):
    model = load_model(name)
    for net in (model.initial, model.transition):
        for i, table in enumerate(net.counts):
            if table is None:
                assert not net.parents[i]
                continue
            q = math.prod(net.bins[p] for p in net.parents[i])
            assert table.shape == (net.bins[i], q)
    sizes = (sum(t.size for t in model.initial.counts), sum(t.size for t in model.transition.counts if t is not None))
    assert sizes == TOTALS[name]


@pytest.mark.parametrize("name", ["fwse", "uncor", GLIDER])
def test_first_parent_varies_fastest(name):
    """The initial networks are chains of full parent sets: summing a table over its child must give the
    previous variable's table, which holds only with the first parent varying fastest."""
    net = load_model(name).initial
    for i in range(1, len(net.labels)):
        previous = net.counts[i - 1]
        assert np.array_equal(net.counts[i].sum(axis=0).reshape(previous.shape), previous)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda t: t.replace("# resample_rates", "# resample_ratez"), "unknown section 'resample_ratez'"),
        (lambda t: t[: t.index("# boundaries")], "missing section"),
        (lambda t: t.replace("# r_initial\n", "# r_initial\n9 "), "r_initial must hold"),
        (lambda t: t.replace("# r_initial\n4 ", "# r_initial\ninf ").replace("# r_transition\n4 ", "# r_transition\ninf "), "r_initial must hold"),
        (lambda t: t.replace("# N_transition\n", "# N_transition\n1 "), "N_transition holds 51745 numbers, its tables need 51744"),
    ],
)
def test_malformed_files_are_refused(edit, match):
    with pytest.raises(ModelFileError, match=match):
        parse_model(edit(GLIDER.read_text()), "glider")


def test_a_byte_order_mark_is_skipped_and_other_bytes_refused():
    """An editor that saves the ASCII file as UTF-8 may put a byte-order mark first: the same model."""
    text = GLIDER.read_bytes()
    marked = parse_model(codecs.BOM_UTF8 + text, "glider")
    assert np.array_equal(marked.initial.counts[-1], parse_model(text, "glider").initial.counts[-1])
    with pytest.raises(ModelFileError, match="glider: not an ASCII model file"):
        parse_model(text.replace(b"# boundaries", "# bo\u00fcndaries".encode()), "glider")


def test_unknown_model_names_the_choices():
    with pytest.raises(ModelFileError, match="neither a bundled model"):
        load_model("no-such-model")


def _exact_marginals(model):
    """Exact marginal of each initial variable after the presets G = 1, A = 4 (the sampler's)."""
    net = model.initial
    joint = np.ones(1)
    shape = []
    preset = {net.labels.index(k): v - 1 for k, v in {"G": 1, "A": 4}.items() if k in net.labels}
    for i in range(len(net.labels)):
        r = net.bins[i]
        if i in preset:
            cond = np.zeros((r, joint.size))
            cond[preset[i]] = 1.0
        else:
            table = net.counts[i]
            cond = table / np.where(table.sum(axis=0) > 0, table.sum(axis=0), 1.0)
            cond[0, table.sum(axis=0) == 0] = 1.0
        joint = (cond * joint[None, :]).reshape(-1)  # child slowest: index = j + q * child
        shape.append(r)
    joint = joint.reshape(shape[::-1])
    return [joint.sum(axis=tuple(a for a in range(len(shape)) if a != len(shape) - 1 - i)) for i in range(len(shape))]


@pytest.mark.parametrize("name", ["fwse", "rotorcraft", "uncor"])
def test_sampled_initial_frequencies_match_the_counts(name):
    model = load_model(name)
    n = 100_000
    bins = sample_initial(model, n, generator(7, 0))
    for i, exact in enumerate(_exact_marginals(model)):
        sampled = np.bincount(bins[:, i], minlength=exact.size) / n
        assert 0.5 * np.abs(sampled - exact).sum() < 0.01, model.initial.labels[i]



@pytest.mark.parametrize(
    "n, rng, prior, message",
    [(-1, 0, 0.0, r"^n must be an integer >= 0 \(got -1\)$"), (3, 0, math.nan, r"^prior must be a number in \[0, inf\] \(got nan\)$"),
     (3, None, 0.0, r"^rng must be a numpy.random.Generator \(got NoneType\)$")],
)  # fmt: skip
def test_sample_initial_names_a_wrong_argument(n, rng, prior, message):
    """It gave numpy's 'negative dimensions are not allowed' for n = -1 and drew from a NaN prior."""
    from losca.errors import ParameterError

    with pytest.raises(ParameterError, match=message):
        sample_initial(load_model("fwse"), n, generator(7, 0) if rng == 0 else rng, prior)

def test_dynamic_variables_stay_within_their_bins():
    model = load_model("fwse")
    tracks = sample_tracks(model, 5000, 60, generator(3, 0))
    edges = {label: model.boundaries[model.index(label)] for label in ("\\dot v", "\\dot h", "\\dot \\psi", "v")}
    hdot = tracks.vertical_rate / FOOT_PER_MINUTE
    psidot = -np.degrees(tracks.turn_rate)
    vdot = np.diff(tracks.speed, axis=1) / KNOT
    for values, label in ((hdot, "\\dot h"), (psidot, "\\dot \\psi"), (vdot, "\\dot v")):
        assert values.min() >= edges[label][0] - 1e-9 and values.max() <= edges[label][-1] + 1e-9, label
        assert np.mean(values == 0.0) > 0.3, label  # the bin straddling zero gives exactly 0
    speed_kt = tracks.speed / KNOT
    assert speed_kt.min() > edges["v"][0] and speed_kt.max() < edges["v"][-1]
    assert tracks.h.min() >= 0.0


def test_tracks_are_euler_steps_with_the_old_speed_and_heading():
    tracks = sample_tracks(load_model("fwme"), 200, 30, generator(4, 0))
    heading = np.cumsum(np.concatenate([np.zeros((200, 1)), tracks.turn_rate[:, :-1]], axis=1), axis=1)
    assert np.allclose(np.diff(tracks.x, axis=1), tracks.speed[:, :-1] * np.cos(heading[:, :-1]), atol=1e-9)
    assert np.allclose(np.diff(tracks.y, axis=1), tracks.speed[:, :-1] * np.sin(heading[:, :-1]), atol=1e-9)
    assert np.allclose(np.diff(tracks.h, axis=1), tracks.vertical_rate[:, :-1], atol=1e-9)
    assert np.all(np.abs(tracks.heading) <= math.pi)


def test_sampling_is_seeded_and_conditioning_is_a_choice():
    model = load_model("fwse")
    a = sample_tracks(model, 300, 40, generator(5, 1))
    b = sample_tracks(model, 300, 40, generator(5, 1))
    assert all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("x", "y", "h", "speed", "turn_rate"))
    c = sample_tracks(model, 300, 40, generator(5, 1), conditioning="upstream")
    assert not np.array_equal(a.x, c.x)


def test_the_chained_glider_network_samples_in_topological_order():
    model = load_model(GLIDER)
    order = model.transition.order()
    nexts = [i for i in order if model.transition.counts[i] is not None]
    assert [model.transition.labels[i] for i in nexts] == ["\\dot h(t+1)", "\\dot \\psi(t+1)", "\\dot v(t+1)"]
    tracks = sample_tracks(model, 500, 30, generator(6, 0))
    assert np.isfinite(tracks.x).all() and tracks.h.min() >= 0.0


def test_tracks_cli_writes_one_row_per_track_per_second(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from losca.cli import main
    from losca.mitll.tracks import TRACK_COLUMNS

    out = tmp_path / "tracks"
    assert main(["tracks", "rotorcraft", "--n", "25", "--seed", "3", "--duration", "20", "--out", str(out)]) == 0
    table = pq.read_table(out / "tracks.parquet")
    assert tuple(table.column_names) == TRACK_COLUMNS and table.num_rows == 25 * 21
    direct = sample_tracks(load_model("rotorcraft"), 25, 20, generator(3, 0))
    assert np.array_equal(table.column("x").to_numpy(), direct.x.reshape(-1))
    assert np.array_equal(table.column("t").to_numpy()[:21], np.arange(21.0))
    assert main(["tracks", "rotorcraft", "--n", "25", "--out", str(out)]) == 2  # not empty without --force
    assert main(["tracks", str(tmp_path / "missing.txt"), "--n", "2", "--out", str(tmp_path / "other")]) == 2
    assert not (tmp_path / "other").exists()
