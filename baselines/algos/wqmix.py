"""Weighted QMIX (Rashid et al. 2020): OW-QMIX and CW-QMIX (docs/reference/algorithms.md §4.3, §4.6, §5.6).

QMIX's training (presets ``ow_qmix`` / ``cw_qmix``, whose values ``depp options ow_qmix`` lists)
with the original-layout QMixer, an unrestricted central ``Q̂*`` (its own GRU agent and a
feed-forward central mixer) that makes the targets, and a weighted QMIX loss: the weight is 1 on
the transitions the weighting favours and ``w`` (α) elsewhere; the target copy covers all four
networks.

Per training call (shapes: B episodes, T transitions, N agents, A actions):

    ū_t      = argmax_{avail} Q_i(τ_t, ·)                    online QMIX agents      [B, T+1, N]
    Q̄_t      = Q̂*_target(s_t, Q̂_i^target(τ_t, ū_t))          target central nets     [B, T+1]
    y_t      = TD(λ) of Q̄                                                             [B, T]
    L_QMIX   = Σ m w_t (Q_tot(s_t, u_t) − y_t)² / Σ m         (no ½: reference)
    L_central = ½ Σ m (Q̂*(s_t, u_t) − y_t)² / Σ m
    loss     = qmix_loss · L_QMIX + central_loss · L_central

with ``w_t`` from :func:`wqmix_weights` (optimistic: 1 where ``Q_tot < y``; central: 1 on the greedy
joint action or where ``y > Q̂*_target(s_t, ū_t)``; α elsewhere).
"""

from __future__ import annotations

from typing import Any, ClassVar

import torch

from baselines.common.options import QMIXER, Option, choice, flag, integer, real
from baselines.common.value_based import TDBatch, ValueDecompositionAlgorithm
from baselines.policies import MlpWeightedQMIXPolicy, WeightedQMIXPolicy

WEIGHTINGS = ("optimistic", "central")


def wqmix_weights(
    weighting: str,
    alpha: float,
    q_tot: torch.Tensor,
    targets: torch.Tensor,
    actions: torch.Tensor | None = None,
    greedy_actions: torch.Tensor | None = None,
    greedy_central_q: torch.Tensor | None = None,
) -> torch.Tensor:
    """The per-transition weights ``w [B, T]`` of WQMIX's QMIX loss (docs/reference/algorithms.md §5.6).

    Args:
        weighting: ``"optimistic"`` (OW) or ``"central"`` (CW).
        alpha: the down-weight α of the other transitions (the option ``w``).
        q_tot: ``[B, T]`` QMIX's ``Q_tot(s_t, u_t)``.
        targets: ``[B, T]`` the targets ``y_t``.
        actions: ``[B, T, N]`` taken actions (CW only).
        greedy_actions: ``[B, T, N]`` QMIX's greedy actions ``ū_t`` (CW only).
        greedy_central_q: ``[B, T]`` ``Q̂*_target(s_t, ū_t)`` (CW only).

    OW: 1 where ``Q_tot < y``, else α. CW: 1 where every agent's action is greedy, or ``y > Q̂*(s, ū)``, else α.
    """
    ones = torch.ones_like(targets)
    if weighting == "optimistic":
        return torch.where(q_tot.detach() < targets, ones, ones * alpha)
    if weighting == "central":
        if actions is None or greedy_actions is None or greedy_central_q is None:
            raise ValueError("wqmix_weights: the central weighting needs actions, greedy_actions and greedy_central_q")
        is_greedy = (actions == greedy_actions).all(dim=-1)  # [B, T]
        return torch.where(is_greedy | (targets > greedy_central_q), ones, ones * alpha)
    raise ValueError(f"weighting must be one of {WEIGHTINGS}, got {weighting!r}")


class WQMIX(ValueDecompositionAlgorithm):
    """Weighted QMIX: a monotonic ``Q_tot`` pulled towards an unrestricted central ``Q̂*`` by a weighted loss.

    Use :class:`OWQMIX` or :class:`CWQMIX` (presets ``ow_qmix`` / ``cw_qmix``), or this class with ``weighting``.
    Options: the value-based ones, the weighting, the loss coefficients, the QMixer's and the
    central networks' below; ``depp options ow_qmix`` lists them all, and the reference's key names
    (``lr``, ``rnn_hidden_dim``, ...) are accepted as aliases.
    """

    policy_aliases: ClassVar[dict[str, type]] = {"RnnPolicy": WeightedQMIXPolicy, "MlpPolicy": MlpWeightedQMIXPolicy}
    mixer = "qmixer"
    #: the weighting fixed by a subclass (None: from the keyword)
    fixed_weighting: ClassVar[str | None] = None
    options = (
        choice("weighting", None, "`optimistic` (OW-QMIX) or `central` (CW-QMIX); None: the class's (`OWQMIX`, `CWQMIX`)", WEIGHTINGS),
        flag("hysteretic_qmix", None, "the reference's switch for the weighting (True: optimistic); must agree with `weighting`"),
        real("w", 0.1, "α, the weight of the down-weighted transitions", unit=True, keep=True, symbol="α"),
        real("qmix_loss", 1.0, "coefficient of the weighted QMIX loss (no ½, as the reference)", low=0, keep=True),
        real("central_loss", 1.0, "coefficient of the central loss (with ½)", low=0, keep=True),
        *QMIXER,
        integer(
            "central_rnn_hidden_dim", 64, "hidden size of the central agent (honoured; the reference reads `rnn_hidden_dim`)", low=1
        ),
        integer("central_mixing_embed_dim", 256, "width of the feed-forward central mixer", low=1),
        integer("central_action_embed", 1, "central values per action", low=1),
        Option(
            "central_mixer", "ff", "the central mixer", "str", "'ff' (the feed-forward mixer of docs/reference/algorithms.md §4.6, "
            "the only one implemented)", lambda v: v == "ff",
        ),
    )  # fmt: skip
    network_options = ("mixing_embed_dim", "hypernet_embed", "hypernet_layers", "monotonic", "positive")
    #: the options that go to the policy (its central networks)
    central_options = ("central_rnn_hidden_dim", "central_mixing_embed_dim", "central_action_embed")

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        super()._check_combinations(values, given, owner)
        cls._resolve_weighting(owner, values["weighting"], values["hysteretic_qmix"])
        clash = [name for name in cls.central_options if name in given and name in (values["policy_kwargs"] or {})]
        if clash:
            raise ValueError(f"{owner}: {', '.join(clash)} given both as an option and in policy_kwargs; give each once")
        if not values["double_q"]:
            raise ValueError(
                f"{owner}: double_q=False, but {cls.__name__}'s greedy next actions always come from the online QMIX agents "
                "(its targets are the central networks'), so the switch would go unread; leave double_q True"
            )

    def _apply_options(self, values: dict[str, Any]) -> None:
        self.weighting = self._resolve_weighting(type(self).__name__, values["weighting"], values["hysteretic_qmix"])
        central = {name: values[name] for name in self.central_options}
        values["policy_kwargs"] = {**central, **(values["policy_kwargs"] or {})}
        self.algo_name = "ow_qmix" if self.weighting == "optimistic" else "cw_qmix"  # saved: `depp eval` and load find the class
        super()._apply_options(values)

    @classmethod
    def _resolve_weighting(cls, name: str, weighting: str | None, hysteretic_qmix: bool | None) -> str:
        from_switch = None if hysteretic_qmix is None else ("optimistic" if hysteretic_qmix else "central")
        chosen = weighting or from_switch or cls.fixed_weighting or "optimistic"
        if chosen not in WEIGHTINGS:
            raise ValueError(f"{name}: weighting must be one of {WEIGHTINGS}, got {chosen!r}")
        for source, value in (("hysteretic_qmix", from_switch), ("the class", cls.fixed_weighting)):
            if value is not None and value != chosen:
                raise ValueError(f"{name}: weighting={chosen!r} contradicts {source} ({value!r}); OW-QMIX is optimistic, CW-QMIX central")
        return chosen

    #: the target comes from the central networks
    uses_target_agent = False

    def target_q_tot(self, td: TDBatch) -> torch.Tensor:
        """``Q̄ [B, T+1]`` = the target central networks at QMIX's greedy actions, ``Q̂*_target(s_t, Q̂_i^target(τ_t, ū_t))``."""
        batch, policy = td.batch, self.policy
        target_central_qs = policy.central_unroll(batch.obs, batch.actions, target=True)  # [B, T+1, N, A]
        at_greedy = target_central_qs.gather(3, td.greedy.unsqueeze(-1)).squeeze(-1)  # [B, T+1, N]
        return policy.central_mix(at_greedy, batch.state, target=True)  # [B, T+1]

    def td_loss(
        self, td: TDBatch, q_tot: torch.Tensor, targets: torch.Tensor, target_tot: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """``qmix_loss · Σ m w (Q_tot − y)² / Σ m + central_loss · ½ Σ m (Q̂* − y)² / Σ m``."""
        batch, policy, mask = td.batch, self.policy, td.batch.mask
        taken = batch.actions  # [B, T+1, N]
        central_qs = policy.central_unroll(batch.obs, taken)  # [B, T+1, N, A]
        central_chosen = central_qs[:, :-1].gather(3, taken[:, :-1].unsqueeze(-1)).squeeze(-1)  # [B, T, N]
        central_q = policy.central_mix(central_chosen, batch.state[:, :-1])  # [B, T]  Q̂*(s_t, u_t)
        weights = wqmix_weights(self.weighting, self.w, q_tot, targets, taken[:, :-1], td.greedy[:, :-1], target_tot[:, :-1])  # [B, T]
        td_error = (q_tot - targets) * mask
        qmix_loss = (weights * td_error**2).sum() / mask.sum()  # Σ m w (Q_tot - y)² / Σ m
        central_error = (central_q - targets) * mask
        central_loss = 0.5 * (central_error**2).sum() / mask.sum()  # ½ Σ m (Q̂* - y)² / Σ m
        self.logger.record("train/qmix_loss", float(qmix_loss.detach()))
        self.logger.record("train/central_loss", float(central_loss.detach()))
        self.logger.record("train/weight_mean", float((weights * mask).sum() / mask.sum()))
        return self.qmix_loss * qmix_loss + self.central_loss * central_loss, td_error

    def central_q_values(self, central_qs: torch.Tensor, actions: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        """Online ``Q̂* [...]`` of joint ``actions [..., N]`` from central utilities ``[..., N, A]`` (diagnostics)."""
        chosen = central_qs.gather(-1, actions.unsqueeze(-1)).squeeze(-1)
        return self.policy.central_mix(chosen, states)


class OWQMIX(WQMIX):
    """Optimistically-weighted QMIX (the paper's "WQMIX" column): weight 1 where ``Q_tot < y``, α elsewhere."""

    algo_name = "ow_qmix"
    fixed_weighting = "optimistic"


class CWQMIX(WQMIX):
    """Centrally-weighted QMIX: weight 1 on the greedy joint action or where ``y > Q̂*(s, ū)``, α elsewhere."""

    algo_name = "cw_qmix"
    fixed_weighting = "central"
