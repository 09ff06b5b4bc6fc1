"""The ``protocol`` section: which stack each robot runs, and every one of its parameters.

Defaults are the authors' (``syncsbc.protocols.stack.StackParams`` holds the same values; a test
keeps the two in step). ``make_stack(scenario.protocol, robot_id, n_classes)`` builds a robot's stack.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from syncsbc.protocols.registry import STACKS, canonical_name
from syncsbc.protocols.stack import StackParams

from .base import Section

_D = StackParams()


class ProtocolConfig(Section):
    """One robot's protocol stack. Times in seconds, probabilities in [0, 1], disagreements in
    squared probability distance (summed over neighbours)."""

    stack: str = Field(
        "esb",
        description=(
            "Built-in stack (pure_sh, esb, esi; Stage-1 only: sample_hold, averaging, entropy, variance), "
            "a user protocol as module:Class, or 'none' (physics only: no classifier, protocol or radio)."
        ),
    )
    params: dict[str, Any] = Field(
        default_factory=dict,
        description="Keyword arguments for a module:Class protocol (built-in stacks use the fields below).",
    )
    # timing
    step_s: float = Field(_D.step_s, gt=0, description="Consensus step period, s (authors: 0.5).")
    # smoothing
    alpha_start: float = Field(_D.alpha_start, gt=0, le=1, description="EWMA alpha at the first prediction (authors: 0.05).")
    alpha_end: float = Field(_D.alpha_end, gt=0, le=1, description="EWMA alpha after the ramp; the constant alpha when alpha_ramp_steps is 0 (authors: 0.4).")
    alpha_ramp_steps: int = Field(_D.alpha_ramp_steps, ge=0, description="Predictions over which alpha ramps linearly; 0 = constant alpha_end (authors: 150).")
    ewma_init: Literal["zero", "first"] = Field(_D.ewma_init, description="EWMA start: 'zero' (authors) or 'first' (the first prediction).")
    # event trigger
    sigma: float = Field(_D.sigma, ge=0, description="Event trigger: sample and send when E_i >= sigma n_i; 0 = every step (authors: 0.02211).")
    min_interval_s: float = Field(_D.min_interval_s, ge=0, description="Minimum time between two triggers, s.")
    neighbour_ttl_s: float = Field(_D.neighbour_ttl_s, gt=0, description="A neighbour not heard for this long is forgotten, s.")
    # Sample-and-Hold
    tau: float = Field(_D.tau, description="Sample-and-Hold: max I_i must reach this to count up, probability (authors: 0.616).")
    rho: float = Field(_D.rho, ge=0, description="Sample-and-Hold: n_i must be at most this to count up (authors: 5.76).")
    hyst: int = Field(_D.hyst, ge=1, description="Qualifying steps before a class turns on, all Stage-1 rules (authors: 5).")
    tau_off: float = Field(_D.tau_off, description="Sample-and-Hold: max I_i below this counts down, probability (authors: 0.3).")
    rho_off: float = Field(_D.rho_off, ge=0, description="Sample-and-Hold: n_i above this counts down (authors: 10).")
    # other Stage-1 rules
    avg_on: float = Field(_D.avg_on, description="Averaging: consensus value to count up, probability.")
    avg_off: float = Field(_D.avg_off, description="Averaging: consensus value below which to count down, probability.")
    entropy_on: float = Field(_D.entropy_on, description="Entropy fusion: certainty-weighted support to count up, in [0, 1].")
    entropy_off: float = Field(_D.entropy_off, description="Entropy fusion: support below which to count down, in [0, 1].")
    variance_on: float = Field(_D.variance_on, description="Neighbor variance: own P to be a candidate class, probability.")
    variance_off: float = Field(_D.variance_off, description="Neighbor variance: own P below which to count down, probability.")
    variance_max: float = Field(_D.variance_max, ge=0, description="Neighbor variance: disagreement at most this to count up.")
    variance_off_max: float = Field(_D.variance_off_max, ge=0, description="Neighbor variance: disagreement above this counts down.")
    # Stage 2
    gossip_roll_s: float = Field(_D.gossip_roll_s, gt=0, description="Boolean gossip epoch roll period, s (authors: 0.8).")
    gossip_merge_s: float = Field(_D.gossip_merge_s, gt=0, description="Boolean gossip: changes rebroadcast at most this often, s (authors' merge: 0.25).")
    quiet_check_s: float = Field(_D.quiet_check_s, gt=0, description="Conclusion check period, ESB and ESI, s (authors: 0.4).")
    esb_quiet_s: float = Field(_D.esb_quiet_s, ge=0, description="ESB concludes once its gossip bits are unchanged this long, s (authors: 3).")
    ibs_quiet_s: float = Field(_D.ibs_quiet_s, ge=0, description="ESI: merged view unchanged this long, s (authors: 2) ...")
    ibs_stable_s: float = Field(_D.ibs_stable_s, ge=0, description="... then its local result stable this long, s (authors: 1).")
    ibs_settle_s: float = Field(_D.ibs_settle_s, ge=0, description="IBS: a claim commits no sooner than this, s.")
    ibs_lease_s: float = Field(_D.ibs_lease_s, ge=0, description="IBS: a token held unchanged this long may be taken over, s.")
    ibs_forward_s: float = Field(_D.ibs_forward_s, ge=0, description="IBS: news merged from a neighbour is forwarded after this, s.")
    min_neighbours: int = Field(_D.min_neighbours, ge=0, description="Live neighbours needed to conclude (ESB, ESI).")
    # anomaly
    anomaly_up: float = Field(_D.anomaly_up, ge=0, description="Anomaly counter increment per disagreement (authors: 2).")
    anomaly_down: float = Field(_D.anomaly_down, ge=0, description="Anomaly counter decrement per agreement (authors: 1).")
    anomaly_half: float = Field(_D.anomaly_half, gt=0, description="Anomaly count at which the likelihood is 0.5.")

    @field_validator("stack")
    @classmethod
    def _known_stack(cls, value: str) -> str:
        key = canonical_name(value)
        if key == "none":  # physics only: no classifier, protocol or radio
            return key
        if ":" in key:
            module, _, attr = key.partition(":")
            if not module or not attr:
                raise ValueError(f"protocol reference {value!r} must look like module:Class")
            return key
        if key not in STACKS:
            raise ValueError(f"unknown stack {value!r}; expected one of {', '.join(STACKS)} or module:Class")
        return key

    @model_validator(mode="after")
    def _params_only_for_user_protocols(self) -> "ProtocolConfig":
        if self.params and ":" not in self.stack:
            raise ValueError("params: only for module:Class protocols; set built-in parameters as fields of 'protocol'")
        StackParams.from_kwargs(self.stack_params())  # the stack-side checks (e.g. alpha ranges) agree
        return self

    def stack_params(self) -> dict[str, Any]:
        """The built-in parameters as keyword arguments (what ``StackParams`` takes)."""
        return {name: getattr(self, name) for name in StackParams.names()}
