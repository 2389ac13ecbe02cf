"""Scripted mode: a parsed script (sim_server.script) sent to a live server.

The lines up to the first wait are sent at once, in order, each as a `cmd` query whose reply
is its ack; time-tagged lines carry `at_sim_time_s` and event-relative ones `at_event`, so the
server schedules them into the core exactly as `udoftt run --script` does (bit-identical
flights). A wait (`until h < 150,000 ft`) holds the lines after it until the live state meets
it. A line with no reply (server gone) is sent again once the server is back; a line that
was acked, accepted or rejected, is never sent again.
"""
from __future__ import annotations

from operator_console.status_line import describe_ack


class ScriptPlayer:
    def __init__(self, script, link, display, origin: str, resume: bool = False):
        self.script = script
        self.link = link
        self.display = display
        self.origin = origin
        self.blocks = script.blocks()
        self.block = 0                  # the block being sent
        self.sent = 0                   # commands of that block already acked
        self.wait_met = False
        self.resume = resume
        self.acks: dict = {}            # command id -> ack
        self.done = False
        self.last = ""
        self._announced = None
        self._retry_said = False
        self.denied = False

    def _where(self, item) -> str:
        return f"{self.script.source}:{item.line}"

    def tick(self, state: dict | None) -> None:
        if self.done or self.link.server_alive is False:
            return
        while self.block < len(self.blocks):
            wait, cmds = self.blocks[self.block]
            if wait is not None and not self.wait_met:
                if state is None or not wait.holds(state):
                    if self._announced is not wait:
                        self._announced = wait
                        self.last = f"waiting: {wait.text}"
                        self.display.message(f"{self._where(wait)}: waiting: {wait.text}")
                    return
                self.wait_met = True
                self.display.message(f"{self._where(wait)}: {wait.text}: met at t "
                                     f"{state.get('t_s', 0.0):.2f} s (frame {state.get('frame')})")
            while self.sent < len(cmds):
                c = cmds[self.sent]
                cid = self.script.command_id(c)
                ack = self.link.command(c.payload(cid, self.origin))
                if ack is None:
                    why = self.link.why_no_reply("cmd")
                    if why is not None:         # alive but silent: denied, not gone
                        self.display.message(f"{self._where(c)}: {c.text}: not sent: {why}")
                        self.done = self.denied = True
                        return
                    if not self._retry_said:
                        self._retry_said = True
                        self.display.message(f"{self._where(c)}: {c.text}: no reply; sending it "
                                             "again when the server answers")
                    return
                self._retry_said = False
                self.acks[cid] = ack
                self.last = f"{c.text}: {describe_ack(ack)}"
                self.display.message(f"{self._where(c)}: {c.text}: {describe_ack(ack)}")
                self.sent += 1
            if self.block == 0 and self.resume:
                self.resume = False
                st = self.link.status() or self.link.state or {}
                if st.get("run_state") == "paused":
                    r = self.link.control("resume")
                    ok = bool(r and r.get("ok"))
                    why = (r or {}).get("reason") or self.link.why_no_reply("control") or "no reply"
                    self.display.message(f"script: first lines acked; resume: "
                                         f"{'ok' if ok else why}")
            self.block += 1
            self.sent = 0
            self.wait_met = False
        self.done = True
        n = len(self.script.commands)
        self.display.message(f"script: {self.script.source}: all {n} command line"
                             f"{'s' if n != 1 else ''} sent")
