"""The compiled (numba) battle kernels against the numpy kernel: bitwise identical trajectories.

``kernel="numba"`` compiles the enemy AI (P1), ground movement on rectangular maps (P2-P3), the
collision pairs (P4) and the feature writer; ``kernel="numpy"`` is the reference. Two envs with the
same seed and the same actions must agree bit for bit (``tobytes``, so even the sign of a zero
counts) in every output and in the engine state, step after step, over random rollouts with
auto-resets, on maps that exercise every kernel and every fallback (walls, air units, healers,
structures, the Colossus-hunting AI).
"""

from __future__ import annotations

import numpy as np
import pytest
from battle_policies import focus_fire, random_available

from depp_envs.battle import BattleEnv
from depp_envs.battle.engine import compiled

SIM_FIELDS = ("x", "y", "hp", "shield", "energy", "cooldown", "last_hit", "alive", "order_kind", "order_target", "goal_x", "goal_y")
SIM_FIELDS += ("attack_count", "fired_target", "tick_count", "pending_burst")


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _assert_same_step(ref, other, ref_env: BattleEnv, other_env: BattleEnv, where: str) -> None:
    for name in ("obs", "state", "avail_actions", "reward", "terminated", "truncated"):
        assert _same(getattr(ref, name), getattr(other, name)), f"{where}: {name} differs"
    assert sorted(ref.info) == sorted(other.info), f"{where}: info keys differ"
    for name, value in ref.info.items():  # battle_won, dead_*, episode_*, final_obs/state/avail on resets
        assert _same(value, other.info[name]), f"{where}: info[{name!r}] differs"
    for name in SIM_FIELDS:
        assert _same(getattr(ref_env.sim, name), getattr(other_env.sim, name)), f"{where}: sim.{name} differs"


def _compare(map_name: str, num_envs: int, n_steps: int, seed: int = 3, policy: str = "random", **kwargs) -> int:
    """Run numpy and numba side by side; returns the number of episodes that ended (auto-resets)."""
    envs = {k: BattleEnv(map_name, num_envs=num_envs, kernel=k, **kwargs) for k in ("numpy", "numba")}
    assert envs["numpy"].active_kernel == "numpy" and envs["numba"].active_kernel == "numba"
    steps = {k: env.reset(seed=seed) for k, env in envs.items()}
    _assert_same_step(steps["numpy"], steps["numba"], envs["numpy"], envs["numba"], f"{map_name} reset")
    rng = np.random.default_rng([seed, 11])
    ended = 0
    for t in range(n_steps):
        avail = steps["numpy"].avail_actions
        actions = focus_fire(envs["numpy"], avail) if policy == "focus" else random_available(avail, rng)
        steps = {k: env.step(actions) for k, env in envs.items()}
        _assert_same_step(steps["numpy"], steps["numba"], envs["numpy"], envs["numba"], f"{map_name} step {t}")
        ended += int((steps["numpy"].terminated | steps["numpy"].truncated).sum())
    return ended


@pytest.mark.parametrize(
    ("map_name", "num_envs", "n_steps"),
    [("3m", 8, 100), ("5m_vs_6m", 8, 100), ("27m_vs_30m", 4, 50), ("MMM2", 4, 50), ("corridor", 4, 40), ("2c_vs_64zg", 2, 25)],
)
def test_numba_kernels_agree_with_numpy(map_name: str, num_envs: int, n_steps: int) -> None:
    ended = _compare(map_name, num_envs, n_steps)
    if map_name in ("3m", "5m_vs_6m"):  # random play loses these quickly: the rollouts include auto-resets
        assert ended > 0


@pytest.mark.parametrize(("map_name", "num_envs"), [("27m_vs_30m", 75), ("3m", 700), ("MMM2", 200)])
def test_threaded_kernels_equal_the_single_threaded_ones(map_name: str, num_envs: int, monkeypatch) -> None:
    """Batches of at least THREADED_MIN_UNITS units split the battles over threads (numba's, or Python threads
    as in a forked child): identical trajectories."""
    from depp_envs.core import threads

    modes = ((1, False), (3, False), (3, True))  # (threads, run as in a forked child)
    before = threads.get_num_threads()
    envs, steps = [], []
    try:
        for n, forked in modes:
            threads.set_num_threads(n)
            env = BattleEnv(map_name, num_envs=num_envs)
            assert compiled.thread_blocks(num_envs, env.sim.n_units) == n  # one block, then three
            envs.append(env)
            monkeypatch.setattr(threads, "_forked_child", forked)
            steps.append(env.reset(seed=5))
        for k in (1, 2):
            _assert_same_step(steps[0], steps[k], envs[0], envs[k], f"{map_name} reset")
        rng = np.random.default_rng(9)
        for t in range(40):
            actions = random_available(steps[0].avail_actions, rng)
            steps = []
            for (n, forked), env in zip(modes, envs):
                threads.set_num_threads(n)
                monkeypatch.setattr(threads, "_forked_child", forked)
                steps.append(env.step(actions))
            for k in (1, 2):
                _assert_same_step(steps[0], steps[k], envs[0], envs[k], f"{map_name} step {t}")
    finally:
        threads.set_num_threads(before)
    assert compiled.thread_blocks(2, compiled.THREADED_MIN_UNITS // 2 - 1) == 1


def test_numba_kernels_agree_under_focus_fire() -> None:
    """Focus fire keeps the units bunched (many collision pairs) and wins 3m (battles end in a win)."""
    assert _compare("3m", 8, 120, policy="focus") > 0


@pytest.mark.parametrize(
    ("map_name", "flags"),
    [
        ("3s5z", {"obs_last_action": True, "obs_timestep_number": True, "state_timestep_number": True}),
        ("5m_vs_6m", {"obs_all_health": False, "state_last_action": False, "move_amount": 3}),
        ("3s_vs_3z", {"obs_all_health": False, "obs_own_health": False, "reward_only_positive": False}),
        ("2s3z", {"obs_pathing_grid": True, "obs_terrain_height": True}),  # numpy feature fallback
        ("8m", {"cooldown_jitter": False, "spawn_jitter": 0.0}),
    ],
)
def test_numba_kernels_agree_with_flags(map_name: str, flags: dict) -> None:
    _compare(map_name, 4, 60, **flags)


def test_kernel_switch_between_steps_keeps_the_trajectory() -> None:
    """Switching ``kernel`` mid-rollout gives the same trajectory as numpy throughout."""
    ref = BattleEnv("5m_vs_6m", num_envs=4, kernel="numpy")
    mixed = BattleEnv("5m_vs_6m", num_envs=4)
    assert mixed.kernel == "auto" and mixed.active_kernel == "numba"
    a, b = ref.reset(seed=9), mixed.reset(seed=9)
    rng = np.random.default_rng(4)
    for t in range(60):
        if t % 10 == 0:
            mixed.kernel = "numpy" if mixed.active_kernel == "numba" else "numba"
        actions = random_available(a.avail_actions, rng)
        a, b = ref.step(actions), mixed.step(actions)
        _assert_same_step(a, b, ref, mixed, f"step {t} ({mixed.active_kernel})")


@pytest.mark.parametrize(
    ("map_name", "num_envs", "fused"),
    [("3m", 8, True), ("2s3z", 8, True), ("27m_vs_30m", 8, True), ("3m", 700, False), ("MMM2", 8, False)]
    + [("corridor", 8, False), ("so_many_baneling", 8, False), ("2c_vs_64zg", 8, False)],
)
def test_fused_ticks_cover_small_open_field_batches(map_name: str, num_envs: int, fused: bool) -> None:
    """One compiled call per env step on rectangular maps without healers, Banelings or Colossi, below the
    threading threshold; the others tick phase by phase (walls, healers, special weapons, big batches)."""
    assert BattleEnv(map_name, num_envs=num_envs, kernel="numba").sim._fused_ticks() is fused
    assert not BattleEnv(map_name, num_envs=num_envs, kernel="numpy").sim._fused_ticks()


@pytest.mark.parametrize(("map_name", "num_envs"), [("3m", 8), ("2s3z", 8), ("3s_vs_5z", 4), ("27m_vs_30m", 2)])
def test_fused_ticks_equal_the_tick_by_tick_kernels(map_name: str, num_envs: int) -> None:
    """The fused tick loop against the same compiled phases called tick by tick: bitwise identical
    (shield regeneration on 2s3z and 3s_vs_5z; auto-resets on 3m)."""
    fused, stepwise = (BattleEnv(map_name, num_envs=num_envs, kernel="numba") for _ in range(2))
    stepwise.sim._fused_ticks = lambda: False
    assert fused.sim._fused_ticks()
    a, b = fused.reset(seed=2), stepwise.reset(seed=2)
    rng = np.random.default_rng(8)
    for t in range(80):
        actions = random_available(a.avail_actions, rng)
        a, b = fused.step(actions), stepwise.step(actions)
        _assert_same_step(b, a, stepwise, fused, f"{map_name} step {t}")


@pytest.mark.parametrize("map_name", ["2c_vs_64zg", "MMM2", "3s_vs_5z"])
def test_deaths_and_regeneration_kernel_equals_the_numpy_phases(map_name: str) -> None:
    """P7 + P8 compiled against ``BattleSim._deaths`` and ``_regenerate`` on mid-battle states with forced
    deaths: Zerg HP regeneration (2c_vs_64zg), Medivac energy (MMM2), Protoss shields (3s_vs_5z)."""
    import copy

    env = BattleEnv(map_name, num_envs=4, kernel="numpy")
    step = env.reset(seed=4)
    rng = np.random.default_rng(1)
    for _ in range(12):
        step = env.step(random_available(step.avail_actions, rng))
    sim = env.sim
    sim.hp[rng.random(sim.hp.shape) < 0.15] = 0.0  # deaths this tick, some of them order targets
    sim.hp[sim.alive] = np.maximum(sim.hp[sim.alive] - 0.5, 0.0)  # room to regenerate
    sim.shield[:] = np.minimum(sim.shield, sim.shield_max * 0.5)
    sim.energy[:] = np.minimum(sim.energy, 10.0)
    sim.last_hit[:, ::2] = sim.tick_count[:, None] - 200  # shields past the regeneration delay for half the units
    ref, ours, before = sim, copy.deepcopy(sim), copy.deepcopy(sim)
    assert ref.alive.any() and (ref.alive & (ref.hp <= 0.0)).any()
    ref._deaths()
    ref._regenerate()
    from depp_envs.battle.data.units import SHIELD_REGEN_DELAY_TICKS, SHIELD_REGEN_PER_TICK, ZERG_REGEN_PER_TICK

    compiled._deaths_regen_kernel(
        *(ours.alive, ours.hp, ours.shield, ours.order_kind, ours.order_target, ours.energy, ours.last_hit, ours.tick_count),
        *(ours.has_shield, ours.shield_max, ours.zerg_regen, ours.hp_max, ours.has_energy, ours._energy_rate, ours.energy_max),
        *(ours._any_shield, ours._any_zerg_regen, ours._any_energy),
        *(SHIELD_REGEN_DELAY_TICKS, SHIELD_REGEN_PER_TICK, ZERG_REGEN_PER_TICK),
    )
    for name in ("alive", "hp", "shield", "energy", "order_kind", "order_target"):
        assert _same(getattr(ref, name), getattr(ours, name)), f"{map_name}: {name} differs"
    regenerated = {"2c_vs_64zg": "hp", "MMM2": "energy", "3s_vs_5z": "shield"}[map_name]
    assert (getattr(ours, regenerated) > getattr(before, regenerated)).any()  # the case under test happened
    assert (before.alive & ~ours.alive).any()


def test_two_overlapping_marines_pushed_apart_by_the_compiled_kernel() -> None:
    """§4.5 by hand: two Marines (radius 0.375) 0.25 apart on x overlap by 0.5; each moves 0.25 away."""
    env = BattleEnv("3m", num_envs=1, kernel="numba", spawn_jitter=0.0)
    env.reset(seed=0)
    sim = env.sim
    sim.alive[0] = False
    sim.alive[0, [0, 1]] = True
    sim.x[0, 0], sim.y[0, 0] = 10.0, 16.0
    sim.x[0, 1], sim.y[0, 1] = 10.25, 16.0
    sim._collide()
    assert sim.x[0, 0] == pytest.approx(9.75, abs=1e-12) and sim.x[0, 1] == pytest.approx(10.5, abs=1e-12)
    assert sim.y[0, 0] == 16.0 and sim.y[0, 1] == 16.0


def test_kernel_argument_is_checked() -> None:
    with pytest.raises(ValueError, match="kernel must be one of"):
        BattleEnv("3m", kernel="cuda")
    env = BattleEnv("3m")
    with pytest.raises(ValueError, match="kernel must be one of"):
        env.kernel = "fast"
    assert env.kernel == "auto"  # a rejected value leaves the setting as it was
    assert env.active_kernel == "numba"  # auto: the compiled kernels (numba is a core dependency)


@pytest.mark.slow
@pytest.mark.parametrize(
    "map_name",
    ["3m", "8m", "25m", "2s3z", "3s5z", "5m_vs_6m", "10m_vs_11m", "27m_vs_30m", "3s_vs_5z", "1c3s5z", "MMM", "MMM2"]
    + ["2s_vs_1sc", "2m_vs_1z", "corridor", "6h_vs_8z", "2c_vs_64zg", "so_many_baneling", "bane_vs_bane", "3s5z_vs_3s6z"],
)
def test_numba_kernels_agree_long_rollouts(map_name: str) -> None:
    _compare(map_name, 16, 400, seed=21)
