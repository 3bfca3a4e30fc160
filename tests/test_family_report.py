"""The course targets over a family, decided on hand-made summaries (holds, fails, undecidable)."""

from __future__ import annotations

import pytest

from flocke.experiments.family_report import evaluate_family, pre_onset_window

DT, W, STEPS = 0.005, 1000, 20_000
MEMBERS = [{"name": "injury-a", "onset": 12_500}, {"name": "slope-b", "onset": 10_000}]


def _summary(seed: int, member: str, arm: str, before: float, after: float, switch: int = 10_000,
             speed: float | None = None, falls: int = 0) -> dict:  # fmt: skip
    """A run whose progress is ``before`` m/s until ``switch`` and ``after`` from then on (speed alike)."""
    made, v = [0.0], []
    for k in range(STEPS // W):
        p = before if k * W < switch else after
        made.append(made[-1] + p * W * DT)
        v.append(speed if speed is not None else p)
    curve = {"window": W, "dt": DT, "v_forward": v, "heading_error": [0.1] * len(v),
             "track": {"x": made, "y": [0.0] * len(made), "heading": [0.0] * len(made), "made_good": made}}  # fmt: skip
    return {"seed": seed, "perturbation": member, "arm": arm, "falls": falls, "learning_curve": curve}


def _experiment(plastic_after: dict, frozen_after: float = 0.2, seeds=(1, 2, 3, 4), lesion_after: float = 0.2,
                frozen_falls: int = 1) -> list[dict]:  # fmt: skip
    out = []
    for s in seeds:
        jitter = 0.01 * s
        out.append(_summary(s, "none", "plastic", 0.5, 0.5 + jitter))
        out.append(_summary(s, "none", "frozen", 0.5, 0.5 + jitter / 2))
        for m in MEMBERS:
            out.append(_summary(s, m["name"], "plastic", 0.5, plastic_after[m["name"]] + jitter, m["onset"]))
            out.append(_summary(s, m["name"], "frozen", 0.5, frozen_after + jitter / 3, m["onset"], falls=frozen_falls))
            out.append(_summary(s, m["name"], "lesion-rstdp", 0.5, lesion_after + jitter / 2, m["onset"]))
    return out


def test_every_target_holds_when_plastic_keeps_its_course_and_rstdp_earns_it():
    res = evaluate_family(_experiment({"injury-a": 0.45, "slope-b": 0.4}), MEMBERS, (10_000, 20_000), ["rstdp"])
    t = res["targets"]
    assert t["unperturbed_progress_over_speed"]["met"] is True
    assert t["family_plastic_minus_frozen"]["met"] is True
    # injury-a switches at 12,500: 3 of the window's 10 stats windows before it, 7 after; slope-b all 10 after
    j = 0.025  # the mean jitter over the seeds
    injury = 0.7 * (0.45 - 0.2) + 0.7 * (j - j / 3)
    slope = (0.4 - 0.2) + (j - j / 3)
    assert t["family_plastic_minus_frozen"]["paired"]["delta"] == pytest.approx((injury + slope) / 2, abs=1e-5)
    recovery = ((0.3 * 0.5 + 0.7 * (0.45 + j)) / 0.5 + (0.4 + j) / 0.5) / 2
    assert t["recovery"]["met"] is True and t["recovery"]["value"] == pytest.approx(recovery, rel=1e-4)
    assert t["no_harm_per_member"]["met"] is True and t["falls"]["met"] is True
    assert t["lesions"]["rstdp"]["met"] is True


def test_harm_on_one_member_low_recovery_and_an_idle_lesion_fail_their_rules():
    data = _experiment({"injury-a": 0.3, "slope-b": 0.1}, frozen_after=0.2, lesion_after=0.2, frozen_falls=0)
    for s in data:  # the lesion's twin of plastic: freezing it changes nothing
        if s["arm"] == "lesion-rstdp":
            s["learning_curve"] = next(
                x["learning_curve"]
                for x in data
                if x["arm"] == "plastic" and x["seed"] == s["seed"] and x["perturbation"] == s["perturbation"]
            )
        if s["arm"] == "plastic" and s["perturbation"] == "slope-b":
            s["falls"] = 1
    t = evaluate_family(data, MEMBERS, (10_000, 20_000), ["rstdp"])["targets"]
    assert t["no_harm_per_member"]["met"] is False and t["no_harm_per_member"]["harmed"] == ["slope-b"]
    assert t["recovery"]["met"] is False
    assert t["falls"]["met"] is False
    assert t["lesions"]["rstdp"]["met"] is False
    assert t["family_plastic_minus_frozen"]["met"] is False


def test_one_seed_leaves_the_paired_targets_undecided():
    data = _experiment({"injury-a": 0.45, "slope-b": 0.4}, seeds=(1,))
    t = evaluate_family(data, MEMBERS, (10_000, 20_000), ["rstdp"])["targets"]
    assert t["family_plastic_minus_frozen"]["met"] is None and t["family_plastic_minus_frozen"]["paired"] is None
    assert t["no_harm_per_member"]["met"] is None
    assert t["lesions"]["rstdp"]["met"] is None
    assert t["recovery"]["met"] is True  # a mean, decided on one seed


def test_the_progress_before_an_onset_is_read_on_the_tracks_samples():
    assert pre_onset_window(12_500, 5000, 1000) == (7000, 12_000)
    assert pre_onset_window(10_000, 5000, 1000) == (5000, 10_000)
