"""The law of [Do2008] compiled with numba (docs/derivation.md; the numpy stages
:mod:`formation_ctrl.control.stage_one`, :mod:`formation_ctrl.control.stage_two` are the
readable reference they are tested against).

- :mod:`.records`: the typed records the compiled entries take (constants, one tick's
  inputs; the outputs are the numpy stages' own records);
- :mod:`.scalar`: the scalar bump, beta, psi and heading-trig functions (eq. 13-14, 21-22,
  25-26, 37-38) and the compiled sums of eq. (44);
- :mod:`.stages`: the compiled entries :func:`.stages.stage_one_rows` and
  :func:`.stages.stage_two_rows`, callable from Python and from compiled code;
- :mod:`.workspace`: their Python face with the numpy stages' signatures.
"""
