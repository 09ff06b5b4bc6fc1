"""Scenario files: validated pydantic models of every section, loading, includes and overrides."""

from .load import dump_scenario, load_scenario, parse_override, scenario_from_dict
from .model import Scenario

__all__ = ["Scenario", "load_scenario", "dump_scenario", "parse_override", "scenario_from_dict"]
