"""The 15-step cognitive loop: each step's input → output contract, the order, B vs C, bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flocke.behavior.drives import Drives
from flocke.behavior.planner import BEHAVIORS, TROT, WALK, Planner
from flocke.cognition.body_schema import SAG, TILT, BodySchema
from flocke.cognition.consistency import PREDICTION_BODY, Consistency
from flocke.cognition.emotions import FEAR, Emotions
from flocke.cognition.loop import enabled_steps
from flocke.cognition.memory import N_KEY, EpisodicMemory
from flocke.cognition.metacognition import Metacognition
from flocke.cognition.neuromodulation import Neuromodulation
from flocke.cognition.pipeline import STEP_NAMES, Pipeline, Step
from flocke.cognition.reward import CombinedReward
from flocke.cognition.state import MODULES, CognitiveState
from flocke.cognition.synaptogenesis import Astrocytes, SpikeWindow, Synaptogenesis
from flocke.cognition.workspace import ERROR, GlobalWorkspace
from flocke.cognition.world_model import WorldModel
from flocke.config import (
    BodySchemaConfig,
    CognitionConfig,
    CombinedRewardConfig,
    ConfigError,
    ConsistencyConfig,
    CouplingsConfig,
    EmotionsConfig,
    MemoryConfig,
    MetacognitionConfig,
    NeuromodulationConfig,
    PlannerConfig,
    SynaptogenesisConfig,
    WorkspaceConfig,
    WorldModelConfig,
)
from flocke.configure import resolve
from flocke.train import Run

DT = 0.005


class _Null:
    def write(self, *a):
        pass

    def flush(self):
        pass


# ---------------------------------------------------------------- pipeline, presets, switching
class _Recorder(Step):
    def __init__(self, number, log):
        self.number, self.name, self.log = number, STEP_NAMES[number - 1], log

    @classmethod
    def build(cls, ctx):
        return None

    def run(self, state):
        self.log.append(self.number)


def test_every_row_of_the_step_table_declares_its_step_whole():
    import dataclasses

    from flocke.cognition.loop import step_class
    from flocke.config import COGNITIVE_STEPS, CognitionConfig

    assert [s.number for s in COGNITIVE_STEPS] == list(range(1, 16))
    fields = {f.name: f.type for f in dataclasses.fields(CognitionConfig)}
    assert list(fields)[:15] == list(STEP_NAMES)
    for spec in COGNITIVE_STEPS:
        assert fields[spec.name] is spec.config
        assert issubclass(step_class(spec), Step) and "build" in vars(step_class(spec))
        assert set(spec.needs) <= set(STEP_NAMES) and spec.preset in ("B", "C")


def test_pipeline_runs_steps_in_paper_order_with_the_substrate_between_7_and_8():
    log = []
    p = Pipeline([_Recorder(n, log) for n in (15, 3, 8, 1, 7, 11)])
    st = CognitiveState()
    p.run(p.pre, st)
    log.append("substrate")
    p.run(p.post, st)
    assert log == [1, 3, 7, "substrate", 8, 11, 15]
    with pytest.raises(ValueError):
        Pipeline([_Recorder(2, log), _Recorder(2, log)])
    bad = _Recorder(4, log)
    bad.name = "memory"
    with pytest.raises(ValueError):
        Pipeline([bad])


def test_presets_b_runs_steps_1_to_6_and_15_and_c_runs_all_15():
    b = enabled_steps(resolve("B").brain.cognition)
    c = enabled_steps(resolve("C").brain.cognition)
    assert b == [STEP_NAMES[i - 1] for i in (1, 2, 3, 4, 5, 6, 15)]
    assert c == list(STEP_NAMES)
    assert enabled_steps(resolve("A").brain.cognition) == []
    off = resolve("C", **{"brain.cognition.dream.enabled": False})
    assert "dream" not in enabled_steps(off.brain.cognition) and len(enabled_steps(off.brain.cognition)) == 14


def test_configuration_rejects_out_of_range_lambdas_and_missing_dependencies():
    with pytest.raises(ConfigError, match=r"\[0, 0.3\]"):
        resolve("C", **{"brain.cognition.combined_reward.lambda_valence": 0.31})
    with pytest.raises(ConfigError, match="memory"):
        resolve("C", **{"brain.cognition.memory.enabled": False})
    with pytest.raises(ConfigError, match="driven"):
        resolve("A", **{"brain.cognition.sense.enabled": True, "brain.cognition.workspace.enabled": True})


@pytest.fixture(scope="module")
def c_run():
    """A C run of 1,200 ticks (two dreams, PCI every 300 ticks)."""
    run = Run(resolve("C", None, steps=10**9, **{"log.stats_every": 10**9, "brain.cognition.pci.every": 300}), None)
    run.advance(1200, _Null())
    return run


@pytest.fixture(scope="module")
def b_run():
    run = Run(resolve("B", None, steps=10**9, **{"log.stats_every": 10**9, "brain.cognition.pci.every": 300}), None)
    run.advance(1200, _Null())
    return run


def test_c_and_b_are_different_runs_and_c_reports_every_step(c_run, b_run):
    assert c_run.brain.cognition.pipeline.names == list(STEP_NAMES)
    assert not np.array_equal(c_run.brain.neural.net.plastic_weights(), b_run.brain.neural.net.plastic_weights())
    assert c_run.obs.tolist() != b_run.obs.tolist()
    stats = c_run.brain.window_stats()
    for key in ("pci", "gwt", "valence", "arousal", "emotion", "drive_dominant", "da", "serotonin", "ne", "ach",
                "concept_nodes", "dream_replays", "curiosity", "confidence", "conflicts"):  # fmt: skip
        assert key in stats, key
    # dreams at ticks 499 and 999 replay every stored episode while fewer than 20 are stored (5, then 10)
    assert stats["dream_replays"] == 15 and stats["gwt"] in MODULES
    s = c_run.summary(1.0, 1200)
    assert s["pci"] is not None and 0.0 < s["pci"] < 1.0 and s["pci_measurements"] == 4
    assert set(s["neuromodulators"]) == {"da", "serotonin", "ne", "ach"}
    assert abs(sum(s["emotion_time"].values()) - 1.0) < 1e-3 and abs(sum(s["gwt_time"].values()) - 1.0) < 1e-3
    assert s["dream_replays"] == 15 and s["dreams"] == 2 and "concept_nodes" in s


def test_b_reports_pci_and_a_reports_null(b_run):
    sb = b_run.summary(1.0, 1200)
    assert sb["pci"] is not None and sb["cognition_steps"] == enabled_steps(resolve("B").brain.cognition)
    a = Run(resolve("A", None, steps=10**9), None)
    a.advance(50, _Null())
    assert a.summary(1.0, 50)["pci"] is None and a.brain.cognition is None


# ---------------------------------------------------------------- step contracts
def test_body_schema_flags_a_joint_that_stops_following_its_command_and_a_tilt():
    schema = BodySchema(BodySchemaConfig(), DT)
    st = CognitiveState()
    st.s[12:16] = 1.0  # feet on the ground
    rng = np.random.default_rng(0)
    for _ in range(2000):  # normal tracking: a small lag with noise
        st.action[:] = rng.uniform(-0.5, 0.5, 12)
        st.joints[:] = st.action - 0.03 + 0.005 * rng.standard_normal(12)
        schema.run(st)
    assert st.anomaly_flags == 0 and st.anomaly == 0.0
    st.joints[:] = st.action - 0.03
    st.joints[4] = st.action[4] + 0.4  # joint 4 is blocked far from its command
    schema.run(st)
    assert st.anomaly_flags & (1 << 4) and st.anomaly_flags & 0xFFF == 1 << 4 and st.anomaly > 0.0
    st.joints[4] = st.action[4] - 0.03
    st.upright, st.s[3] = 0.5, -0.5
    schema.run(st)
    assert st.anomaly_flags & TILT and st.anomaly_flags & SAG and st.anomaly == 1.0


def _wm_state(rng):
    st = CognitiveState()
    st.s[:] = rng.uniform(-0.5, 0.5, 16)
    return st


def test_world_model_learns_and_a_surprising_transition_raises_error_and_curiosity():
    rng = np.random.default_rng(1)
    wm = WorldModel(WorldModelConfig(), DT, np.random.default_rng(2), 0.3)
    st = _wm_state(rng)
    A = 0.1 * rng.standard_normal((16, 12))
    pes = []
    for _ in range(6000):  # a plant: Δs = A·a − 0.05·s
        st.action[:] = rng.uniform(-1, 1, 12)
        st.s_prev[:] = st.s
        st.s[:] = st.s_prev + A @ st.action - 0.05 * st.s_prev
        wm.run(st)
        pes.append(st.pe_world)
    assert np.mean(pes[-500:]) < 0.2 * np.mean(pes[:100])  # it learned
    usual_pe, usual_cur = np.mean(pes[-500:]), st.curiosity
    st.s_prev[:] = st.s
    st.s[:] = st.s_prev + 0.5  # a jump no action explains
    wm.run(st)
    assert st.pe_world > 20 * usual_pe and st.curiosity > 0.9 > usual_cur
    assert np.abs(st.prediction_error).min() > 0.2


def test_a_fall_drives_valence_negative_and_walking_well_positive():
    emo = Emotions(EmotionsConfig(), DT, 0.5)
    st = CognitiveState()
    st.upright, st.s[4] = 1.0, 0.3
    for _ in range(1000):
        emo.run(st)
    assert st.valence > 0.2 and st.emotion in ("calm", "joy") and st.markers[0] > 0.2
    st.fallen = True
    for _ in range(800):
        emo.run(st)
    assert st.valence < -0.8 and st.arousal > 0.8 and st.emotion == FEAR
    assert st.markers[1] > 0.8 and st.markers[0] == 0.0  # the threat marker, no reward marker


def test_memory_is_bounded_and_recall_biases_the_behavior_that_went_well():
    cfg = MemoryConfig(capacity=16, episode_ticks=10, retrieve_every=1)
    current = {"b": WALK}
    mem = EpisodicMemory(cfg, lambda: current["b"])
    st = CognitiveState()
    for k in range(100):  # context A: trotting went well, walking badly
        current["b"] = TROT if k % 2 else WALK
        st.s[:8] = 0.5
        st.valence = 0.8 if current["b"] == TROT else -0.2
        for _ in range(10):
            st.tick += 1
            mem.run(st)
    assert mem.count == 16 and mem.stored == 100 and mem.keys.shape == (16, N_KEY)
    assert st.familiarity > 0.99
    assert st.memory_bias[BEHAVIORS.index(TROT)] > 0.0 > st.memory_bias[BEHAVIORS.index(WALK)]
    assert abs(st.memory_bias).max() <= cfg.bias_limit
    st.s[:8] = -0.9  # an unfamiliar context: no advice
    mem.retrieve(mem._key * 0 - 0.9, st)
    assert st.familiarity < 0.01


def test_the_planner_enters_a_behavior_memory_favours_more_readily():
    def trot_at(bias):
        planner = Planner(PlannerConfig(), DT, np.random.default_rng(0))
        d = Drives(resolve("B").brain.behavior.drives, DT)
        d.exploration = 0.57  # just below trot_enter = 0.6
        for _ in range(500):
            planner.step(d, 0.0, False, 0.0, False, bias)
        return planner.behavior

    bias = np.zeros(len(BEHAVIORS))
    assert trot_at(None) == WALK and trot_at(bias) == WALK
    bias[BEHAVIORS.index(TROT)] = 0.05
    assert trot_at(bias) == TROT


def _workspace_state():
    st = CognitiveState(n_broadcast=2 * 8 * WorkspaceConfig().broadcast_pool)
    st.familiarity = 0.5
    return st


def test_the_workspace_winner_changes_when_its_module_salience_dominates():
    ws = GlobalWorkspace(WorkspaceConfig(), DT, 0.3)
    st = _workspace_state()
    rng = np.random.default_rng(3)
    winners = []
    for _ in range(3000):
        st.s[:] = 0.1 * rng.standard_normal(16)
        st.action_prev[:] = st.action
        st.action[:] = 0.1 * rng.standard_normal(12)
        st.predicted[:] = st.s + 0.01 * rng.standard_normal(16)
        st.prediction_error[:] = 0.01 * rng.standard_normal(16)
        st.valence = 0.1 * rng.standard_normal()
        ws.run(st)
        winners.append(st.winner)
    assert len(set(winners[-1000:])) >= 4  # in quiet times the modules take turns
    st.prediction_error[:] = 0.5  # a large, unexplained error
    ws.run(st)
    assert st.winner == ERROR and st.broadcasting
    assert np.allclose(st.content, 1.0)  # the error content, in σ units, clipped
    b = st.broadcast.reshape(8, 2, -1)
    assert np.all(b[:, 0] == WorkspaceConfig().broadcast_gain) and np.all(b[:, 1] == 0.0)  # push pools only


def test_metacognition_confidence_falls_when_errors_rise_and_learning_progress_tracks_them():
    meta = Metacognition(MetacognitionConfig(), DT, None)
    st = CognitiveState()
    for k in range(4000):  # errors falling: learning
        st.pe_world = 0.02 * math.exp(-k / 1000)
        meta.run(st)
    assert st.learning_progress > 0.3 and st.confidence > 0.9
    for _ in range(200):  # errors ten times the usual
        st.pe_world = 0.05
        meta.run(st)
    assert st.confidence < 0.3 and st.learning_progress < 0.0
    st.winner = 2
    for _ in range(4000):
        meta.run(st)
    assert st.module_activity.argmax() == 2 and st.module_activity[2] > 0.9


def test_consistency_detects_a_body_anomaly_the_prediction_does_not_share():
    con = Consistency(ConsistencyConfig(), DT)
    st = CognitiveState()
    st.curiosity = 0.4
    for _ in range(200):
        con.run(st)
    assert st.conflict_flags == 0 and st.conflict < 0.01
    st.anomaly = 1.0
    for _ in range(400):
        con.run(st)
    assert st.conflict_flags & PREDICTION_BODY and st.conflict > 0.9


def test_combined_reward_adds_the_weighted_intrinsic_terms():
    cfg = CombinedRewardConfig(neuromodulated=False)
    step = CombinedReward(cfg, NeuromodulationConfig(), None)
    st = CognitiveState()
    st.reward_ext = 0.4
    st.curiosity, st.drive_satisfaction, st.valence = 0.5, 0.2, -0.5
    step.run(st)
    r_int = 0.1 * 0.5 + 0.05 * 0.0 + 0.2 * 0.2 + 0.1 * -0.5
    assert st.reward_int == pytest.approx(r_int) and st.reward_total == pytest.approx(0.4 + r_int)
    mod = CombinedReward(CombinedRewardConfig(), NeuromodulationConfig(), None)
    st.ach = 0.9  # three times ACh's base: λ_c 0.1 → 0.3 (the cap)
    mod.run(st)
    assert st.reward_int == pytest.approx(0.3 * 0.5 + 0.2 * 0.2 * st.da / 0.5 + 0.1 * -0.5 * st.serotonin / 0.5)


def test_empowerment_grows_with_the_actions_influence_on_the_next_state():
    wm = WorldModel(WorldModelConfig(), DT, np.random.default_rng(0), 0.3)
    wm.pe_slow = 1e-4
    step = CombinedReward(CombinedRewardConfig(), NeuromodulationConfig(), wm)
    e1 = step.empowerment()
    wm.W1[:, 16:] *= 10.0
    assert step.empowerment() > e1 > 0.0
    wm.W1[:, 16:] = 0.0
    assert step.empowerment() == 0.0


def test_neuromodulators_follow_the_markers_and_set_exploration_and_learning_rate():
    nm_cfg = NeuromodulationConfig()
    nm = Neuromodulation(nm_cfg, CouplingsConfig(), DT, confidence_gate=False)
    st = CognitiveState()
    st.markers[:] = (0.0, 1.0, 0.0, 0.0)  # threat
    for _ in range(2000):
        nm.run(st)
    assert st.ne > 0.7 and st.serotonin < 0.4 and st.da < 0.3 and st.exploration_scale > 1.3
    assert st.eta_scale < 0.6
    st.markers[:] = (1.0, 0.0, 0.0, 1.0)  # reward and calm
    for _ in range(4000):
        nm.run(st)
    assert st.da > 0.7 and st.eta_scale > 1.4 and st.exploration_scale == pytest.approx(1.0, abs=0.01)
    gated = Neuromodulation(nm_cfg, CouplingsConfig(confidence_exploration=True), DT, confidence_gate=True)
    st.confidence = 0.0
    gated.run(st)
    assert st.exploration_scale == pytest.approx(0.3, abs=0.01)  # the floor


def test_recurring_spike_patterns_become_concept_nodes_and_the_graph_stays_bounded():
    cfg = SynaptogenesisConfig(window_ticks=1, capacity=4, candidates=8, activity_tau=0.05)  # centring: 10 windows
    n = 400
    window = SpikeWindow(n, 1)
    syn = Synaptogenesis(cfg, window, np.arange(n), DT, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    prototypes = [rng.random(n) < 0.2 for _ in range(6)]
    st = CognitiveState()

    def show(p):
        noisy = p ^ (rng.random(n) < 0.03)  # each presentation flips 3 % of the neurons
        window.add(noisy.astype(np.int64))
        syn.run(st)

    for p in prototypes[:4]:  # the first presentations are novel
        show(p)
        assert st.concept_novelty == 1.0
    for _ in range(4):
        for p in prototypes[:4]:
            show(p)
    assert syn.nodes == 4 and syn.recognised > 0 and st.concept_novelty == 0.0
    assert syn.n_edges >= 3  # the cycle 0 → 1 → 2 → 3 → 0 is in the graph
    for _ in range(5):  # two more concepts through four slots: the least used are replaced
        for p in prototypes[4:]:
            show(p)
    assert syn.nodes == 4 and syn.formed == 6 and syn.edges.shape == (4, 4)
    before = syn.formed
    for _ in range(40):  # patterns that never recur stay candidates
        window.add((rng.random(n) < 0.2).astype(np.int64))
        syn.run(st)
    assert syn.formed == before and syn.cand.shape == (8, cfg.signature_dims)


def test_astrocyte_gate_opens_at_its_reference_rate_and_closes_above_and_below():
    a = Astrocytes(3, 0.05, 0.05, 10.0)
    for _ in range(200):
        a.update(np.array([0.0, 0.5, 2.5]))  # 0, 10, 50 Hz
    assert a.gate[1] == pytest.approx(1.0, abs=1e-3) and a.gate[0] == 0.0 and a.gate[2] < 0.2


# ---------------------------------------------------------------- steps on the network
def test_a_dream_changes_only_plastic_weights_and_restores_the_waking_state(c_run):
    brain = c_run.brain
    net, dream = brain.neural.net, brain.cognition.pipeline.get("dream")
    w0, s0 = net.plastic_weights(), net.static_weights()
    fm0, cpg0 = brain.cerebellum.fm.W.copy(), brain.cpg.phase.copy()
    waking = {k: getattr(net, k).copy() for k in (*net._STATE_ARRAYS, "counts", "noise_std")}
    clock = (net.steps, net.d_now, net.reward_sum, net.rng.bit_generator.state)
    assert dream.dream() == min(20, dream.memory.replayable().size) > 10
    np.testing.assert_array_equal(net.static_weights(), s0)  # cerebellar and every other static synapse
    np.testing.assert_array_equal(brain.cerebellum.fm.W, fm0)
    np.testing.assert_array_equal(brain.cpg.phase, cpg0)
    changed = net.plastic_weights() != w0
    assert changed.sum() > 1000
    for k, v in waking.items():
        np.testing.assert_array_equal(getattr(net, k), v, err_msg=k)
    assert (net.steps, net.d_now, net.reward_sum, net.rng.bit_generator.state) == clock and net.plasticity.enabled


def test_hebbian_learning_touches_only_plastic_synapses(c_run):
    brain = c_run.brain
    net, heb = brain.neural.net, brain.cognition.pipeline.get("hebbian")
    s0, w0 = net.static_weights(), net.p_csr[:, 0].copy()
    st = brain.cognition.state
    window = heb.window
    window.n, window.closed = window.ticks, True
    heb.run(st)
    assert st.hebbian_updates > 0
    assert np.count_nonzero(net.p_csr[:, 0] != w0) > 0
    np.testing.assert_array_equal(net.static_weights(), s0)


def test_pci_of_a_silent_network_is_below_that_of_an_active_one(b_run):
    from flocke.cognition.pci import perturbational_complexity

    probe = b_run.brain.cognition.probe
    net = b_run.brain.neural.net
    active = perturbational_complexity(net, b_run.brain.neural.drive, probe.pulse, 20.0, 10, np.random.default_rng(0))
    a = Run(resolve("A", None, steps=10**9), None)  # the same network, never driven: silent
    silent_net = a.brain.neural.net
    pulse = silent_net.populations["sensory"].start + np.arange(0, silent_net.populations["sensory"].size, 2)
    silent = perturbational_complexity(silent_net, np.zeros(silent_net.n), pulse, 20.0, 10, np.random.default_rng(0))
    assert 0.0 <= silent < active - 0.05 and active < 1.0


def test_pci_measurement_does_not_disturb_the_run():
    def run(pci_on):
        cfg = resolve(
            "B", None, steps=10**9, **{"brain.cognition.pci.enabled": pci_on, "brain.cognition.pci.every": 100}
        )
        r = Run(cfg, None)
        actions = []
        for _ in range(350):
            r.advance(r.step + 1, _Null())
            actions.append(r.brain.action.copy())
        return r, np.array(actions)

    on, a_on = run(True)
    off, a_off = run(False)
    assert on.brain.cognition.probe.count == 3
    np.testing.assert_array_equal(a_on, a_off)
    np.testing.assert_array_equal(on.brain.neural.net.plastic_weights(), off.brain.neural.net.plastic_weights())


def test_every_store_is_bounded(c_run):
    loop = c_run.brain.cognition
    cfg = CognitionConfig()
    mem, syn = loop.pipeline.get("memory"), loop.pipeline.get("synaptogenesis")
    assert mem.keys.shape[0] == cfg.memory.capacity and mem.seqs.shape[:2] == (cfg.memory.capacity, cfg.dream.seq_len)
    assert syn.centroids.shape[0] == cfg.synaptogenesis.capacity and syn.nodes <= cfg.synaptogenesis.capacity
    assert syn.edges.shape == (cfg.synaptogenesis.capacity,) * 2
    assert loop.state.broadcast.shape == (2 * 8 * cfg.workspace.broadcast_pool,)


def test_the_configurations_population_names_are_the_networks():
    from flocke.config import POPULATION_NAMES, SNNConfig
    from flocke.neural.wiring import layout

    assert tuple(p.name for p in layout(SNNConfig(), 49, 12)) == POPULATION_NAMES
    with pytest.raises(ConfigError, match="population"):
        resolve("C", **{"brain.cognition.synaptogenesis.populations": ["cortex"]})
