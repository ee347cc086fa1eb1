"""The shared trainer's own parts: the configs' shared checks, one line each for all
three training configs; the seeded batches; curves.png from panels."""

import numpy as np
import pytest

from w2s_drake.affordance.training import AffordanceTrainConfig
from w2s_drake.baselines.cvae_training import CVAETrainConfig
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_training import TrainConfig
from w2s_drake.learning.trainer import Panel, mean_sums, save_curves, shuffled_batches

CONFIGS = (TrainConfig, AffordanceTrainConfig, CVAETrainConfig)


@pytest.mark.parametrize("schema", CONFIGS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(
    "field, value, message",
    [
        ("task", "push", r"\.task 'push' not in \('grasp', 'place'\)"),
        ("epochs", 0, r"\.epochs must be >= 1, got 0"),
        ("lr", 0.0, r"\.lr must be > 0, got 0.0"),
        ("num_threads", -1, r"\.num_threads must be >= 0: -1"),
        ("device", "tpu", r"\.device 'tpu': not cpu or cuda"),
    ],
)
def test_every_training_config_refuses_bad_shared_fields(schema, field, value, message):
    with pytest.raises(ValueError, match=f"^{schema.__name__}{message}$"):
        schema(**{field: value})


def test_the_task_counts_are_checked_by_name():
    with pytest.raises(ValueError, match="AffordanceTrainConfig.batch_scenes"):
        AffordanceTrainConfig(batch_scenes=0)
    with pytest.raises(ValueError, match="CVAETrainConfig.coverage_samples"):
        CVAETrainConfig(coverage_samples=0)
    with pytest.raises(ValueError, match="TrainConfig.chunk_len"):
        TrainConfig(chunk_len=0)


def test_batches_partition_the_samples_in_a_seeded_order():
    a = shuffled_batches(10, 4, np.random.default_rng([3, 1]))
    b = shuffled_batches(10, 4, np.random.default_rng([3, 1]))
    c = shuffled_batches(10, 4, np.random.default_rng([3, 2]))
    assert [len(x) for x in a] == [4, 4, 2]
    assert sorted(np.concatenate(a)) == list(range(10))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
    assert mean_sums({"loss": 6.0, "kl": 3.0, "n": 3}) == {
        "train_loss": 2.0,
        "train_kl": 1.0,
    }


def test_curves_are_drawn_from_panels(tmp_path):
    history = [
        {"epoch": e, "train_loss": 1 / e, "val_loss": 1.5 / e} for e in (1, 2, 3)
    ]
    panels = [
        Panel("loss", [("train_loss", "train"), ("val_loss", "val")]),
        Panel("AUROC", [("val_auroc", "")], references=[(0.5, "chance")], log=True),
    ]
    save_curves(tmp_path, history, panels)
    png = (tmp_path / ckpt.CURVES).read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 1000
