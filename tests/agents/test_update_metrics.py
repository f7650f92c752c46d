"""What learners record of their updates between two readings: ``UpdateMetrics`` (the DQN
family's loss and sampled batch statistics) and ``MetricMeans`` (named running means)."""

from __future__ import annotations

import math

from morl.agents.update_metrics import MetricMeans, UpdateMetrics


def test_metric_means_report_fixed_names_in_order_with_nan_where_none_was_added():
    means = MetricMeans(("critic_loss", "actor_loss", "q_mean"))
    means.add("actor_loss", 2.0)
    means.add("critic_loss", 1.0)
    means.add("critic_loss", 4.0)
    assert means.count("critic_loss") == 2 and means.count("q_mean") == 0
    taken = means.take()
    assert list(taken) == ["critic_loss", "actor_loss", "q_mean"]
    assert taken["critic_loss"] == 2.5 and taken["actor_loss"] == 2.0
    assert math.isnan(taken["q_mean"])
    # A new reading starts empty.
    again = means.take()
    assert list(again) == ["critic_loss", "actor_loss", "q_mean"]
    assert all(math.isnan(v) for v in again.values())


def test_metric_means_without_fixed_names_report_what_the_updates_gave():
    means = MetricMeans()
    means.add_all({"loss": 1.0, "entropy": 0.5})
    means.add_all({"loss": 3.0, "entropy": 1.5})
    assert means.take(("loss", "entropy", "grad_norm")) == {"loss": 2.0, "entropy": 1.0}
    empty = means.take(("loss", "grad_norm"))
    assert list(empty) == ["loss", "grad_norm"] and all(math.isnan(v) for v in empty.values())


def test_update_metrics_sample_the_first_update_after_each_reading():
    metrics = UpdateMetrics()
    assert metrics.sample_due()
    metrics.sample(grad_norm=3.0, q_mean=-1.0)
    assert not metrics.sample_due()
    metrics.add_loss(1.0)
    metrics.add_loss(2.0)
    assert metrics.take() == {"loss": 1.5, "q_mean": -1.0, "grad_norm": 3.0}
    taken = metrics.take()
    assert math.isnan(taken["loss"]) and math.isnan(taken["grad_norm"])
    assert metrics.sample_due()
