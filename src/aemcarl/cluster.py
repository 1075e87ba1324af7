"""Ray, started or joined in one place, so that a local instance listens on loopback alone.

`aemcarl benchmark --ray` and `aemcarl train --ray` both come here. With an address (`--ray-address`)
the cluster a user runs is joined as it is. Without one a local instance is started with `workers`
CPUs and no dashboard, on 127.0.0.1: on Linux Ray takes the address of the default route's interface
as its node address and its servers listen on every interface, and it turns `127.0.0.1` given as the
node address back into that one. Ray's switch for a machine that is not part of a cluster
(`RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`, its default on macOS and Windows) makes the node address the
loopback one, and then its servers listen there alone; the address of the started node is checked.
"""

from __future__ import annotations

import os
from types import ModuleType

from aemcarl.errors import DependencyNotInstalled

LOOPBACK = "127.0.0.1"
NOT_A_CLUSTER = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def import_ray() -> ModuleType:
    """Ray, or a one-line error naming the extra that installs it."""
    try:
        import ray
    except ImportError as exc:
        raise DependencyNotInstalled("--ray needs Ray: pip install 'aemcarl[ray]'") from exc
    return ray


def start_ray(workers: int, address: str | None = None) -> bool:
    """Start a local Ray on loopback (or join `address`) unless one is running; True if this call started it.

    The caller that started it shuts it down (`ray.shutdown()`); one already running is left as it was.
    """
    ray = import_ray()
    if ray.is_initialized():
        return False
    if address:
        ray.init(address=address, log_to_driver=False)
        return True
    from ray._private import ray_constants

    os.environ[NOT_A_CLUSTER] = "0"  # for the processes Ray starts: they read it when they import Ray
    ray_constants.ENABLE_RAY_CLUSTER = False  # this process read it when it imported Ray
    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    addresses = sorted({node["NodeManagerAddress"] for node in ray.nodes()})
    if addresses != [LOOPBACK]:
        ray.shutdown()
        raise RuntimeError(f"a local Ray instance came up on {addresses}, not on {LOOPBACK} alone: stopped")
    return True
