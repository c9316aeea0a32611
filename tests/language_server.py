"""A small Language Server Protocol client over stdio (JSON-RPC with Content-Length headers): enough of it to ask
yaml-language-server, as an editor does, what it shows for a file: its diagnostics, a completion, a hover.

Every wait is for a message the server sends (a response, the diagnostics of the file opened), never for a time;
the timeout is only there so that a server that hangs fails the test instead of the suite."""

from __future__ import annotations

import json
import queue
import subprocess
import threading
from pathlib import Path
from typing import Any

TIMEOUT = 120.0  # s: a hung server, not a slow one


class LanguageServer:
    """One server process; ``open`` a document (by path, with its text) and ask about it."""

    def __init__(self, command: list[str], root: Path) -> None:
        self.process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL
        )
        self._messages: queue.Queue[dict[str, Any]] = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self._next_id = 0
        self._opened = 0
        self.diagnostics: dict[str, list[dict[str, Any]]] = {}
        self.settings = {
            "yaml": {"validate": True, "hover": True, "completion": True, "schemaStore": {"enable": False}}
        }
        capabilities = {
            "textDocument": {
                "hover": {"contentFormat": ["markdown", "plaintext"]},
                "completion": {"completionItem": {"snippetSupport": False, "documentationFormat": ["markdown"]}},
                "publishDiagnostics": {},
            },
            "workspace": {"configuration": True},
        }
        self.request("initialize", {"processId": None, "rootUri": root.as_uri(), "capabilities": capabilities})
        self.notify("initialized", {})
        self.notify("workspace/didChangeConfiguration", {"settings": self.settings})

    # -- the protocol --------------------------------------------------------------------------------------------

    def _read(self) -> None:
        stream = self.process.stdout
        assert stream is not None
        while True:
            headers = {}
            while True:
                line = stream.readline()
                if not line:
                    return
                text = line.decode().strip()
                if not text:
                    break
                key, value = text.split(":", 1)
                headers[key.lower()] = value.strip()
            self._messages.put(json.loads(stream.read(int(headers["content-length"]))))

    def _send(self, message: dict[str, Any]) -> None:
        body = json.dumps(message).encode()
        assert self.process.stdin is not None
        self.process.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
        self.process.stdin.flush()

    def notify(self, method: str, params: dict[str, Any]) -> None:
        self._send({"jsonrpc": "2.0", "method": method, "params": params})

    def request(self, method: str, params: dict[str, Any]) -> Any:
        self._next_id += 1
        wanted = self._next_id
        self._send({"jsonrpc": "2.0", "id": wanted, "method": method, "params": params})
        while True:
            message = self._next()
            if message.get("id") == wanted and "method" not in message:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result")

    def _next(self) -> dict[str, Any]:
        try:
            message = self._messages.get(timeout=TIMEOUT)
        except queue.Empty:
            raise TimeoutError(f"yaml-language-server said nothing for {TIMEOUT:g} s") from None
        method = message.get("method")
        if method == "textDocument/publishDiagnostics":
            params = message["params"]
            self.diagnostics[params["uri"]] = params["diagnostics"]
        elif method is not None and "id" in message:  # the server asks: its settings, or what we do not handle
            items = message.get("params", {}).get("items", [])
            result = None
            if method == "workspace/configuration":
                result = [self.settings.get(item.get("section", ""), None) for item in items]
            self._send({"jsonrpc": "2.0", "id": message["id"], "result": result})
        return message

    # -- what an editor asks -------------------------------------------------------------------------------------

    def open(self, path: Path, text: str | None = None) -> list[dict[str, Any]]:
        """Open ``path`` (with ``text``, or the file's own): the diagnostics the server publishes for it."""
        uri = self._uri(path)
        document = {"uri": uri, "languageId": "yaml", "version": 1, "text": path.read_text() if text is None else text}
        self.notify("textDocument/didOpen", {"textDocument": document})
        while uri not in self.diagnostics:
            self._next()
        found = self.diagnostics[uri]
        self.notify("textDocument/didClose", {"textDocument": {"uri": uri}})
        return found

    def _uri(self, path: Path) -> str:
        # a new document each time, in the file's folder (where its schema line points from): the diagnostics the
        # server clears for the last document it closed are not this one's
        self._opened += 1
        return path.resolve().with_name(f"{path.stem}.{self._opened}{path.suffix}").as_uri()

    def completion(self, path: Path, text: str, line: int, character: int) -> list[dict[str, Any]]:
        """The items offered at (line, character) of ``text`` opened as ``path``."""
        return self._at("textDocument/completion", path, text, line, character) or []

    def hover(self, path: Path, text: str, line: int, character: int) -> str:
        """The hover's Markdown at (line, character) of ``text`` opened as ``path`` ('' when none)."""
        found = self._at("textDocument/hover", path, text, line, character)
        return "" if not found else found["contents"]["value"]

    def _at(self, method: str, path: Path, text: str, line: int, character: int) -> Any:
        uri = self._uri(path)
        document = {"uri": uri, "languageId": "yaml", "version": 1, "text": text}
        self.notify("textDocument/didOpen", {"textDocument": document})
        position = {"textDocument": {"uri": uri}, "position": {"line": line, "character": character}}
        found = self.request(method, position)
        result = found.get("items", []) if method.endswith("completion") and isinstance(found, dict) else found
        self.notify("textDocument/didClose", {"textDocument": {"uri": uri}})
        return result

    def shutdown(self) -> None:
        self.request("shutdown", {})
        self.notify("exit", {})
        self.process.wait(timeout=TIMEOUT)
