#!/usr/bin/env python3
"""Watch a live campaign without Foxglove: ``python3 scripts/live_snapshot.py ws://127.0.0.1:8765 --png OUT.png``.

Connects to the live view of ``run_campaign.py --live`` as a Foxglove
WebSocket client, subscribes to every channel, collects until the campaign
ends (the server closes) or ``--seconds`` pass, decodes the messages by the
schemas the server advertised and draws them: the scene (tracks, vessels,
route), the online robustness per requirement and the campaign status.
Useful over ssh or in CI; docs/live_view.png was made this way.

``--write-layout FILE`` writes the Foxglove layout of the live view (and of
recorded runs converted with ``replay.py --foxglove``) instead; it is
shipped as docs/foxglove/autosim_layout.json.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="live_snapshot.py", description=__doc__.split("\n\n")[1])
    parser.add_argument("url", nargs="?", help="the live view, ws://HOST:PORT")
    parser.add_argument("--png", type=Path, help="where to draw what was received")
    parser.add_argument("--seconds", type=float, default=600.0,
                        help="stop after this long if the campaign has not ended (default 600)")
    parser.add_argument("--write-layout", type=Path, metavar="FILE",
                        help="write the Foxglove layout to FILE and exit")
    args = parser.parse_args(argv)
    if args.write_layout is not None:
        import json

        from test_manager.orchestration.live_view import layout

        args.write_layout.write_text(json.dumps(json.loads(layout()), indent=2) + "\n",
                                     encoding="utf-8")
        return 0
    if args.url is None or args.png is None:
        parser.error("give the live view's URL and --png OUT.png (or --write-layout FILE)")
    import websockets
    from test_manager.analysis.live_client import collect, decode, draw

    try:
        received = collect(args.url, timeout=args.seconds)
    except (OSError, websockets.exceptions.WebSocketException) as error:
        print(f"live_snapshot: cannot connect to {args.url}: {error}", file=sys.stderr)
        return 2
    counts = Counter(topic for topic, _t, _data in received.messages)
    print(f"received {len(received.messages)} messages: "
          + ", ".join(f"{topic} ×{n}" for topic, n in sorted(counts.items())))
    draw(decode(received), args.png)
    print(f"drawn to {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
