"""A checkpoint judged on held-out scenes: the summary's figures are the metrics of
its own predictions, overall and per env type, with a reliability plot."""

import dataclasses as dc
import json

import numpy as np
import torch
from test_training import CONFIG, samples

from w2s_drake.affordance.checkpoint_evaluation import evaluate_checkpoint
from w2s_drake.affordance.metrics import auroc
from w2s_drake.affordance.network import AffordanceNetwork
from w2s_drake.affordance.training import predict, train_affordance
from w2s_drake.learning import checkpoint as ckpt


def test_the_summary_holds_the_metrics_of_the_checkpoints_predictions(tmp_path):
    train, test = samples(8, 0), samples(6, 3)
    torch.manual_seed(0)
    train_affordance(
        dc.replace(CONFIG, epochs=2), tmp_path / "ckpt", samples=train, progress=False
    )
    summary = evaluate_checkpoint(
        tmp_path / "ckpt", ["synthetic"], tmp_path / "eval", samples=test
    )
    network = AffordanceNetwork(CONFIG.network)
    ckpt.load_weights(tmp_path / "ckpt" / ckpt.BEST_WEIGHTS, network)
    logits = predict(network, test)
    labels = np.concatenate([s.labels for s in test])
    overall = summary["overall"]
    assert overall["rollouts"] == len(labels) == 6 * 12
    assert overall["positives"] == int(labels.sum())
    assert overall["auroc"] == auroc(logits, labels > 0.5)
    assert overall["scenes"] == 6
    assert set(summary["by_env_type"]) == {str(s.env_type) for s in test}
    assert sum(v["rollouts"] for v in summary["by_env_type"].values()) == 72
    assert sum(r["count"] for r in summary["calibration"]) == 72
    written = json.loads((tmp_path / "eval" / "summary.json").read_text())
    assert written["overall"] == overall
    assert (tmp_path / "eval" / "reliability.png").stat().st_size > 1000
