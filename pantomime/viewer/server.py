"""A meshcat server bound to this machine only (127.0.0.1).

meshcat 0.3's own server (``meshcat.Visualizer()`` / ``meshcat-server``) binds its ZeroMQ
socket to 127.0.0.1 but its HTTP and websocket port with tornado's default address, which
is every interface (0.0.0.0 and ::): anyone on the network could watch or drive the scene.
This module runs the same server (``ZMQWebSocketBridge``) with the HTTP port bound to
127.0.0.1. Run it alone with ``python -m pantomime.viewer.server``.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys

LOCALHOST = "127.0.0.1"


def _local_bridge_class():
    import tornado.web
    from meshcat.servers import zmqserver

    class LocalApplication(tornado.web.Application):
        """A tornado application whose ``listen`` always binds to 127.0.0.1."""

        def listen(self, port, address=LOCALHOST, **kwargs):
            return super().listen(port, address=LOCALHOST, **kwargs)

    class LocalBridge(zmqserver.ZMQWebSocketBridge):
        """meshcat's bridge with the HTTP/websocket port on 127.0.0.1 only."""

        def make_app(self):
            app = super().make_app()
            return LocalApplication(app.wildcard_router.rules)

    return LocalBridge


def main(argv: list[str] | None = None) -> int:
    """Serve the meshcat viewer on 127.0.0.1 and print ``zmq_url=`` and ``web_url=``.

    ``--parent PID`` (given by :func:`start_server`): end when that process has gone, even
    if it was killed with no chance to stop this one (the server runs in its own session,
    so a Ctrl-C in the terminal goes to the command, which stops it).
    """
    import argparse

    parser = argparse.ArgumentParser(prog="python -m pantomime.viewer.server", description=main.__doc__)
    parser.add_argument("--parent", type=int, help="process id to end with")
    parent = parser.parse_args(argv).parent
    if parent is not None:
        from ..process_lifetime import end_with_parent

        end_with_parent(parent)
    bridge = _local_bridge_class()(host=LOCALHOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


def start_server() -> tuple[subprocess.Popen, str, str]:
    """Start the localhost-only server as a child process.

    Returns:
        ``(process, zmq_url, web_url)``; the process is killed when Python exits, and ends by
        itself if this process is killed (``--parent``).
    """
    from meshcat.servers.zmqserver import match_web_url, match_zmq_url

    from ..errors import PantomimeError
    from ..process_lifetime import helper_environment

    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "pantomime.viewer.server", "--parent", str(os.getpid())],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        env=helper_environment(),
        start_new_session=True,
    )
    atexit.register(stop_server, proc)
    lines: list[str] = []
    stdout = proc.stdout
    if stdout is None:  # cannot happen with stdout=PIPE; says so to the type checker
        raise PantomimeError("the meshcat server has no output pipe")
    while len(lines) < 2:
        line = stdout.readline().decode("utf-8").strip()
        if not line and proc.poll() is not None:
            raise PantomimeError(f"the meshcat server exited (code {proc.returncode}) before it was ready")
        if line.startswith(("zmq_url=", "web_url=")):
            lines.append(line)
    zmq_url = match_zmq_url(next(x for x in lines if x.startswith("zmq_url=")))
    web_url = match_web_url(next(x for x in lines if x.startswith("web_url=")))
    return proc, zmq_url, web_url


def stop_server(proc: subprocess.Popen) -> None:
    """Stop a server started by :func:`start_server` (idempotent)."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()


if __name__ == "__main__":
    sys.exit(main())
