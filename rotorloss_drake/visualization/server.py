"""Starting a Meshcat server safely: on the loopback interface unless a host
is asked for (``--host`` on the command line; docs/input_contract.md)."""


def create_meshcat(host: str = "localhost", port=None):
    """A Meshcat server listening on ``host`` only (default: the loopback
    interface), on ``port`` (None: the first free from 7000; 0: an
    ephemeral port).  Drake's own "listening" log line is silenced: the
    command prints the URL itself when it is meant to be opened."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatParams

    params = MeshcatParams(host=host, port=port)
    log = logging.getLogger("drake")  # pydrake routes Drake's log through it
    before = log.level
    log.setLevel(logging.WARNING)
    try:
        return Meshcat(params)
    except RuntimeError as e:
        raise ValueError(f"host {host}: Meshcat could not listen there "
                         f"({' '.join(str(e).split())[:120]})")
    finally:
        log.setLevel(before)
