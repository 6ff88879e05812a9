"""The reduced-gradient controller's contract for Python peers: the messages
(`rg_ipc.messages`), the services with the contract's settings (`rg_ipc.ports`), and helpers
for a planner (`SetpointStream`) and a servo driver (`ServoDriver`) in `rg_ipc.peers`.
"""
from .messages import *  # noqa: F401,F403
from .ports import Instance, receive_all  # noqa: F401
from .peers import SetpointStream, ServoDriver, Ticker, monotonic_ns  # noqa: F401
