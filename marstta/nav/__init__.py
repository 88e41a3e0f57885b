"""The closed-loop agent stack: the classical navigator (map -> TTA-GEP cost -> plan ->
pure pursuit -> replan), the path follower and the registry of agents by name."""

from .agents import Agent, available_agents, make_agent, register_agent
from .navigator import Navigator
from .params import NavigatorParams
from .pursuit import PurePursuit, PursuitParams

__all__ = ["Agent", "Navigator", "NavigatorParams", "PurePursuit", "PursuitParams",
           "available_agents", "make_agent", "register_agent"]
