"""rotorloss_drake.drake_compat: pydrake's template scope found from the
frame, as inspect.stack() found it, without reading source files."""

import inspect

from pydrake.common import cpp_template

from rotorloss_drake import drake_compat


def _original(frame=2):  # pydrake's own body of _get_module_from_stack
    return inspect.getmodule(inspect.stack()[frame][0])


def _ask(f):
    return f()


def test_the_module_is_found_from_the_same_frame():
    import sys
    assert cpp_template._get_module_from_stack is drake_compat.module_from_frame
    here = sys.modules[__name__]
    assert _ask(drake_compat.module_from_frame) is _ask(_original) is here
    assert drake_compat.module_from_frame(1) is _original(1) is here


def test_our_template_systems_keep_their_scalar_conversion():
    from pydrake.autodiffutils import AutoDiffXd

    from rotorloss_drake.plant import RotorLossQuadrotor_
    plant = RotorLossQuadrotor_[float]()
    assert type(plant.ToAutoDiffXd()) is RotorLossQuadrotor_[AutoDiffXd]
    scope = RotorLossQuadrotor_[float].ToScalarType._scope
    assert scope.__name__ == "pydrake.systems.scalar_conversion"
