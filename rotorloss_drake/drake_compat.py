"""One workaround for pydrake, applied on import.

pydrake names the module of each scalar-converted system's ``ToScalarType``
template method from the call stack (``cpp_template._get_module_from_stack``)
with ``inspect.stack()``, which reads the source lines of every frame on the
stack: ~25 ms a call inside an import, eight calls to define this package's
two template systems, 0.2 s of every CLI start.  The replacement returns the
same module from the same frame without reading any source."""

import inspect
import sys

from pydrake.common import cpp_template


def module_from_frame(frame=2):
    """The module of the frame ``frame`` levels up from here: what
    ``inspect.getmodule(inspect.stack()[frame][0])`` returns."""
    return inspect.getmodule(sys._getframe(frame))


if hasattr(cpp_template, "_get_module_from_stack"):
    cpp_template._get_module_from_stack = module_from_frame
