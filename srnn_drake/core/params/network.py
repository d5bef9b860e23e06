"""The state-neuron grid, context neurons, weights and decoding (``network``).

No ``from __future__ import annotations`` here: the YAML loader reads the
field types at run time.
"""

from dataclasses import dataclass

from srnn_drake.core.params.checks import check, check_choice

SPIKING_MODES = ("wta", "bernoulli")
WEIGHT_STORAGES = ("auto", "dense", "banded")
CODINGS = ("full", "plane_depth")


@dataclass
class NetworkParams:
    """The state-neuron grid, context neurons, weights and decoding."""

    # State neurons along x and along y: a 2-D grid has grid_size^2 neurons (>= 3).
    grid_size: int = 15
    # 3-D workspaces only (station.workspace.depth > 0): state neurons along the
    # depth axis (>= 2), at the plane's spacing; 0 = the rule: as many as fit
    # the workspace depth at that spacing, round(depth / spacing) + 1 (8 for
    # the provisional depth 1.0 at grid_size 15). A grid is n x n x depth_size.
    depth_size: int = 0
    # Recurrent init w_ik = A exp(-|p_i - p_k|^2 / (2 sigma^2)) + c: A.
    recurrent_gain: float = 16.0
    # sigma of the recurrent init, in grid spacings (> 0). Also the width of
    # the Gaussian responsibilities used to encode trajectories.
    recurrent_width: float = 2.0
    # c of the recurrent init (negative: far neurons inhibit). Cancels under
    # winner-take-all spiking; matters for Bernoulli spiking.
    recurrent_offset: float = -2.0
    # Context neurons per via point (>= 1), scattered around it.
    context_neurons: int = 8
    # Std of the Gaussian scatter of context neurons around their via point.
    context_spread: float = 0.05
    # Context weights theta_jk = B exp(-(|c_j - p_k| / a)^beta): B, a, beta.
    context_gain: float = 1.0
    context_scale: float = 0.7
    context_shape: float = 1.0
    # Per-step spike probability of an active context neuron, in (0, 1].
    context_rate: float = 0.8
    # "wta": one state spike per step drawn from softmax(u);
    # "bernoulli": each neuron spikes independently with sigmoid(u).
    spiking: str = "wta"
    # Std of the causal Gaussian decoding window, in network steps (> 0).
    decode_width: float = 2.0
    # How the recurrent weights are stored: "banded" keeps w on a square of
    # half-width band_radius grid spacings around each neuron and one
    # constant (the offset c) for all farther pairs, and samples exactly from
    # it; "dense" the full K x K matrix (the reference sampler). "auto" is
    # "banded" when the stencil is smaller than the grid (n >= 18 by default).
    weight_storage: str = "auto"
    # Stencil radius of the banded weights, grid spacings; 0 = automatic (the
    # initial Gaussian's tail beyond it is below 1e-3 nats).
    band_radius: float = 0.0
    # How a 3-D grid codes the state: "full", one neuron per grid point (the
    # reference); "plane_depth", a plane population (grid_size^2) and a depth
    # population (the depth neurons) with four weight blocks (core/factorized.py,
    # docs/threed.md "Factorized code"). 3-D only, with spiking: wta.
    coding: str = "full"

    def validate(self) -> None:
        check(int(self.grid_size) == self.grid_size and self.grid_size >= 3,
               f"network.grid_size must be an integer >= 3, got {self.grid_size}")
        check(int(self.depth_size) == self.depth_size and (self.depth_size == 0
                                                           or self.depth_size >= 2),
               f"network.depth_size must be 0 (the rule) or an integer >= 2, "
               f"got {self.depth_size}")
        check(self.recurrent_width > 0,
               f"network.recurrent_width must be > 0, got {self.recurrent_width}")
        check(int(self.context_neurons) == self.context_neurons and self.context_neurons >= 1,
               f"network.context_neurons must be an integer >= 1, got {self.context_neurons}")
        check(self.context_spread >= 0,
               f"network.context_spread must be >= 0, got {self.context_spread}")
        check(self.context_scale > 0,
               f"network.context_scale must be > 0, got {self.context_scale}")
        check(self.context_shape > 0,
               f"network.context_shape must be > 0, got {self.context_shape}")
        check(0 < self.context_rate <= 1,
               f"network.context_rate must be in (0, 1], got {self.context_rate}")
        check_choice("network.spiking", self.spiking, SPIKING_MODES)
        check(self.decode_width > 0,
               f"network.decode_width must be > 0, got {self.decode_width}")
        check_choice("network.weight_storage", self.weight_storage, WEIGHT_STORAGES)
        check(self.band_radius >= 0,
               f"network.band_radius must be >= 0, got {self.band_radius}")
        check_choice("network.coding", self.coding, CODINGS)
        check(self.coding == "full" or self.spiking == "wta",
               f"network.coding: {self.coding} draws one neuron per population and step "
               f"and needs network.spiking: wta, got {self.spiking!r}")
