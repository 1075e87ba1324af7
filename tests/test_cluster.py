"""A local Ray instance listens on loopback alone, whichever command starts it."""

import ipaddress

import psutil
import pytest

from aemcarl.cluster import LOOPBACK, start_ray

ray = pytest.importorskip("ray")


def _loopback(ip: str) -> bool:
    address = ipaddress.ip_address(ip)
    return (getattr(address, "ipv4_mapped", None) or address).is_loopback  # ::ffff:127.0.0.1 too


def _listening(pids: set[int]) -> set[str]:
    """The addresses the TCP servers of these processes listen on."""
    return {c.laddr.ip for c in psutil.net_connections(kind="tcp")
            if c.status == psutil.CONN_LISTEN and c.pid in pids}


def test_a_local_ray_is_started_on_loopback_and_a_running_one_is_left_alone():
    assert start_ray(1)
    try:
        assert [node["NodeManagerAddress"] for node in ray.nodes()] == [LOOPBACK]
        ray.get(ray.remote(lambda: 1).remote())  # a task has run: a worker process is up and serving too
        ray_processes = {p.pid for p in psutil.Process().children(recursive=True)} | {psutil.Process().pid}
        listening = _listening(ray_processes)
        assert listening and all(map(_loopback, listening)), listening  # Ray's default: every interface
        assert not start_ray(1)  # already running: joined as it is, not started again
    finally:
        ray.shutdown()
