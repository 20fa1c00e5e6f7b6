"""The random-mission study: missions that lose rotors at random points of
the route, on several pillar fields.  It runs on the campaign engine
(issue 24: one study engine)::

    rotorloss campaign examples/campaigns/static.yaml --out out/static --workers 2
    rotorloss campaign examples/campaigns/staged.yaml --out out/staged --workers 2
    python -m rotorloss_drake.campaign.tables out/static out/staged

``static.yaml`` is the study's single-rotor kind (300 missions on the default
field, field_a and field_b), ``staged.yaml`` its staged kind (an opposing pair,
then a third rotor 10-30 s later).  The lever sets of the ablations are the
configuration files in ``examples/configs/levers/``.  The study's committed
rows (``docs/studies/missions_*/cases.jsonl``, from the engine this module held
before) each carry the ``rotorloss mission`` command line that flies the case
again.

This module draws the transition-envelope figure::

    python -m rotorloss_drake.studies.missions --figure docs/figures/transition_envelope.png
"""

import argparse

from ..config import load_config
from ..plotting.envelope_figures import write_envelope_figure


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", metavar="PNG", required=True,
                    help="write the transition-envelope figure (default field, route seed 0)")
    ap.add_argument("--config", metavar="FILE.yaml", default=None,
                    help="configuration (e.g. examples/configs/levers/none.yaml)")
    a = ap.parse_args(argv)
    try:
        cfg = load_config(a.config)
    except ValueError as e:
        ap.error(str(e))
    path, e = write_envelope_figure(a.figure, cfg)
    print(f"wrote {path} (route exposure {e:.3f})")


if __name__ == "__main__":
    main()
