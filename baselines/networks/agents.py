"""Per-agent networks shared by all agents (parameter sharing), algorithms.md §2.2.

Both agents map agent inputs ``x_t^i = [o_t^i, onehot(u_{t-1}^i), onehot(i)]`` to one output per
action. They offer two entry points:

- ``step(x [M, in], h [M, H]) -> (out [M, A], h')``: one time step, used while acting;
- ``unroll(x [M, T, in]) -> out [M, T, A]``: a whole padded sequence from a zero hidden state,
  used in training (the GRU runs as one fused ``nn.GRU`` call instead of a Python loop).
"""

from __future__ import annotations

import torch
from torch import nn


def _orthogonal_init(module: nn.Module, output_layer: nn.Linear, gain: float) -> None:
    for layer in module.modules():
        if isinstance(layer, nn.Linear):
            nn.init.orthogonal_(layer.weight, gain=gain if layer is output_layer else 1.0)
            nn.init.zeros_(layer.bias)


class RNNAgent(nn.Module):
    """``Linear(in, H) -> ReLU -> GRUCell(H, H) -> [LayerNorm(H)] -> Linear(H, A)``.

    Args:
        input_dim: size of the agent input.
        hidden_size: H (``rnn_hidden_dim``), 64 by default (256 in ``qmix_large``).
        n_outputs: one output per action (Q-values or logits).
        use_layer_norm: LayerNorm on the GRU output before the last layer.
        use_orthogonal: orthogonal weights, zero biases, gain ``gain`` on the output layer.
        gain: output-layer gain of the orthogonal initialisation.
    """

    recurrent = True

    def __init__(
        self,
        input_dim: int,
        hidden_size: int = 64,
        n_outputs: int = 1,
        use_layer_norm: bool = False,
        use_orthogonal: bool = False,
        gain: float = 0.01,
    ) -> None:
        super().__init__()
        self.input_dim = int(input_dim)
        self.hidden_size = int(hidden_size)
        self.fc1 = nn.Linear(self.input_dim, self.hidden_size)
        # nn.GRU with one layer has exactly GRUCell's parameters (weight_ih, weight_hh, bias_ih, bias_hh)
        self.rnn = nn.GRU(self.hidden_size, self.hidden_size, batch_first=True)
        self.layer_norm = nn.LayerNorm(self.hidden_size) if use_layer_norm else None
        self.fc2 = nn.Linear(self.hidden_size, int(n_outputs))
        if use_orthogonal:
            _orthogonal_init(self, self.fc2, gain)

    def init_hidden(self, batch: int, device: torch.device | str | None = None) -> torch.Tensor:
        """Zero hidden states ``[batch, H]``."""
        return torch.zeros(batch, self.hidden_size, device=device if device is not None else self.fc1.weight.device)

    def step(self, x: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """One step: ``x [M, in]``, ``h [M, H]`` -> ``(out [M, A], h' [M, H])``."""
        y = torch.relu(self.fc1(x))
        rnn = self.rnn
        h = torch.gru_cell(y, h, rnn.weight_ih_l0, rnn.weight_hh_l0, rnn.bias_ih_l0, rnn.bias_hh_l0)
        z = self.layer_norm(h) if self.layer_norm is not None else h
        return self.fc2(z), h

    def unroll(self, x: torch.Tensor) -> torch.Tensor:
        """A whole sequence from a zero hidden state: ``x [M, T, in]`` -> ``out [M, T, A]``."""
        y = torch.relu(self.fc1(x))
        z, _ = self.rnn(y)
        if self.layer_norm is not None:
            z = self.layer_norm(z)
        return self.fc2(z)


class MLPAgent(nn.Module):
    """Feed-forward agent ``Linear(in, H) -> ReLU -> Linear(H, H) -> ReLU -> Linear(H, A)`` (no memory).

    The hidden-state arguments exist for interface compatibility; the state is passed through unchanged.
    """

    recurrent = False

    def __init__(
        self,
        input_dim: int,
        hidden_size: int = 64,
        n_outputs: int = 1,
        use_layer_norm: bool = False,
        use_orthogonal: bool = False,
        gain: float = 0.01,
    ) -> None:
        super().__init__()
        self.input_dim = int(input_dim)
        self.hidden_size = int(hidden_size)
        layers: list[nn.Module] = [
            nn.Linear(self.input_dim, self.hidden_size),
            nn.ReLU(),
            nn.Linear(self.hidden_size, self.hidden_size),
            nn.ReLU(),
        ]
        if use_layer_norm:
            layers.append(nn.LayerNorm(self.hidden_size))
        self.body = nn.Sequential(*layers)
        self.fc_out = nn.Linear(self.hidden_size, int(n_outputs))
        if use_orthogonal:
            _orthogonal_init(self, self.fc_out, gain)

    def init_hidden(self, batch: int, device: torch.device | str | None = None) -> torch.Tensor:
        return torch.zeros(batch, self.hidden_size, device=device if device is not None else self.fc_out.weight.device)

    def step(self, x: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.fc_out(self.body(x)), h

    def unroll(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc_out(self.body(x))


#: agent kinds by name (policies choose one; later issues may add more)
AGENTS: dict[str, type[nn.Module]] = {"rnn": RNNAgent, "mlp": MLPAgent}


def build_agent(kind: str, input_dim: int, n_outputs: int, **kwargs) -> nn.Module:
    """Instantiate the agent network ``kind`` (``"rnn"`` or ``"mlp"``)."""
    if kind not in AGENTS:
        raise ValueError(f"unknown agent network {kind!r}; known: {sorted(AGENTS)}")
    return AGENTS[kind](input_dim, n_outputs=n_outputs, **kwargs)
