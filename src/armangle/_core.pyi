# Type stub of the native core (cpp/, built into armangle._core): its entry points take and
# return numpy arrays and are documented in cpp/bind_*.cpp; to the type checker each is Any.
from typing import Any

def __getattr__(name: str) -> Any: ...
