"""Receive a multipart upload straight to disk, counting bytes as they arrive.

FastAPI's ``UploadFile`` spools the whole body before the route runs; an
upload route here instead reads the request stream itself, so the size limit
holds while streaming (whatever Content-Length said), the zip lands in the
catalogue's staging folder (not ``/tmp``), and nothing is kept on failure.

Text fields that hold JSON (``metadata``) are checked as they arrive with
:func:`selvedge.catalogue.metadata.parse_json_text` — depth, number sizes,
no NaN or Infinity — so no route ever parses hostile JSON; the parsed value is
kept in :attr:`Upload.json`.
"""

from __future__ import annotations

import codecs
import os
from dataclasses import dataclass, field
from pathlib import Path

import anyio
from python_multipart.exceptions import FormParserError
from python_multipart.multipart import MultipartParser, parse_options_header
from starlette.requests import ClientDisconnect, Request

from selvedge.catalogue.metadata import JSONLimitError, parse_json_text
from selvedge.errors import InputError
from selvedge.server.errors import ApiError

#: Bytes a multipart body may carry besides the file (fields, part headers, boundaries).
FORM_OVERHEAD = 256 * 1024
#: Largest text field.
MAX_FIELD_BYTES = 64 * 1024
#: Text fields holding JSON, checked on arrival (see :func:`check_json_field`).
JSON_FIELDS = ("metadata",)


def _size(n: int) -> str:
    return f"{n / (1 << 20):.1f} MiB" if n >= 1 << 20 else f"{n / 1024:.0f} KiB" if n >= 1024 else f"{n} bytes"


@dataclass
class Upload:
    """What a multipart form carried: one file (on disk) and text fields."""

    file_field: str | None = None
    filename: str | None = None
    path: Path | None = None
    size: int = 0
    fields: dict[str, str] = field(default_factory=dict)
    #: The JSON fields parsed (safely) as they arrived.
    json: dict[str, object] = field(default_factory=dict)


def check_json_field(name: str, text: str) -> object:
    """A JSON form field parsed as untrusted input; ApiError 400 ``invalid_value`` (the code of every
    metadata problem) saying what to fix, with the limit in ``detail``.  Blank text is no value (None)."""
    if not text.strip():
        return None
    try:
        return parse_json_text(text, what=name, fix="send a JSON object of field: value pairs")
    except JSONLimitError as exc:
        raise ApiError(400, "invalid_value", str(exc), detail={"field": name, **exc.detail}) from None
    except InputError as exc:
        raise ApiError(400, "invalid_value", str(exc), detail={"field": name}) from None


def multipart_boundary(request: Request) -> bytes:
    """The boundary of a multipart/form-data request, or 415."""
    ctype, params = parse_options_header(request.headers.get("content-type", ""))
    if ctype != b"multipart/form-data" or not params.get(b"boundary"):
        raise ApiError(
            415,
            "unsupported_media_type",
            "Send the capture as multipart/form-data with the zip in the field 'file' (e.g. curl -F file=@capture.zip).",
        )
    return params[b"boundary"]


def check_content_length(request: Request, max_file_bytes: int) -> None:
    """Refuse at once a body that says it is larger than allowed (413), or a malformed length (400)."""
    raw = request.headers.get("content-length")
    if raw is None:
        return
    if not raw.strip().isdigit():
        raise ApiError(400, "bad_request", "The Content-Length header is not a number; send a well-formed request.")
    if int(raw) > max_file_bytes + FORM_OVERHEAD:
        raise ApiError(
            413,
            "payload_too_large",
            f"The upload is {_size(int(raw))}; capture zips may be at most {_size(max_file_bytes)}.",
            detail={"limit_bytes": max_file_bytes},
        )


async def receive_upload(
    request: Request,
    target: Path,
    *,
    file_fields: tuple[str, ...],
    text_fields: tuple[str, ...],
    max_file_bytes: int,
    json_fields: tuple[str, ...] = JSON_FIELDS,
) -> Upload:
    """Parse the request's multipart body: the file part is written to ``target``.

    Raises :class:`ApiError` for a body over the limit (413), unknown or
    repeated fields and malformed multipart data (400), and for a text field
    named in ``json_fields`` that is not safe JSON (400 ``invalid_value``, as
    soon as the field has arrived).  ``target`` may be left behind on failure;
    the caller owns its folder.
    """
    boundary = multipart_boundary(request)
    check_content_length(request, max_file_bytes)
    upload = Upload()
    state: dict = {"headers": [], "name": b"", "value": b"", "kind": None, "field": None, "data": bytearray(),
                   "ended": False}
    pending: list[bytes] = []
    total = 0

    def on_part_begin() -> None:
        state.update(headers=[], kind=None, field=None, data=bytearray())

    def on_header_field(data: bytes, start: int, end: int) -> None:
        state["name"] += data[start:end]

    def on_header_value(data: bytes, start: int, end: int) -> None:
        state["value"] += data[start:end]

    def on_header_end() -> None:
        state["headers"].append((state["name"].lower(), state["value"]))
        state["name"] = state["value"] = b""

    def on_headers_finished() -> None:
        disposition = next((v for k, v in state["headers"] if k == b"content-disposition"), b"")
        _, options = parse_options_header(disposition)
        if b"name" not in options:
            raise ApiError(400, "bad_upload", "A form part has no name; send the fields file, metadata and name.")
        name = options[b"name"].decode("utf-8", "replace")
        known = (*file_fields, *text_fields)
        if name not in known:
            raise ApiError(
                400, "bad_upload", f"Unknown form field {name!r}; send only {', '.join(known)}.",
                detail={"field": name, "known": list(known)},
            )
        if name in upload.fields or name == upload.file_field:
            raise ApiError(400, "bad_upload", f"The form field {name!r} is given twice; send it once.")
        if name in file_fields:
            if upload.file_field is not None:
                raise ApiError(400, "bad_upload", "The form holds more than one file; send one capture zip.")
            upload.file_field = name
            filename = options.get(b"filename", b"")
            upload.filename = filename.decode("utf-8", "replace") if filename else None
            upload.path = target
            state["kind"] = "file"
        else:
            state["kind"] = "text"
        state["field"] = name

    def on_part_data(data: bytes, start: int, end: int) -> None:
        chunk = data[start:end]
        if state["kind"] == "file":
            upload.size += len(chunk)
            if upload.size > max_file_bytes:
                raise ApiError(
                    413, "payload_too_large",
                    f"The capture zip is over {_size(max_file_bytes)}, the most an upload may be; send a smaller capture.",
                    detail={"limit_bytes": max_file_bytes},
                )
            pending.append(bytes(chunk))
        else:
            state["data"].extend(chunk)
            if len(state["data"]) > MAX_FIELD_BYTES:
                raise ApiError(
                    413, "payload_too_large", f"The form field {state['field']!r} is over {_size(MAX_FIELD_BYTES)}; send less."
                )

    def on_part_end() -> None:
        if state["kind"] == "text":
            try:
                text = codecs.decode(bytes(state["data"]), "utf-8")
            except UnicodeDecodeError:
                raise ApiError(400, "bad_upload", f"The form field {state['field']!r} is not UTF-8 text.") from None
            if state["field"] in json_fields:
                upload.json[state["field"]] = check_json_field(state["field"], text)
            upload.fields[state["field"]] = text

    def on_end() -> None:
        state["ended"] = True

    parser = MultipartParser(
        boundary,
        {
            "on_part_begin": on_part_begin,
            "on_part_data": on_part_data,
            "on_part_end": on_part_end,
            "on_header_field": on_header_field,
            "on_header_value": on_header_value,
            "on_header_end": on_header_end,
            "on_headers_finished": on_headers_finished,
            "on_end": on_end,
        },
    )
    fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    out = os.fdopen(fd, "wb")
    try:
        async for chunk in request.stream():
            total += len(chunk)
            if total > max_file_bytes + FORM_OVERHEAD:
                raise ApiError(
                    413, "payload_too_large",
                    f"The upload is over {_size(max_file_bytes)}, the most a capture zip may be; send a smaller capture.",
                    detail={"limit_bytes": max_file_bytes},
                )
            try:
                parser.write(chunk)
            except FormParserError:
                raise ApiError(400, "bad_upload", "The multipart body is malformed; send a well-formed form.") from None
            if pending:
                data = b"".join(pending)
                pending.clear()
                await anyio.to_thread.run_sync(out.write, data)
        parser.finalize()
        if not state["ended"]:
            raise ApiError(400, "bad_upload", "The multipart body is incomplete; send the whole form.")
    except ClientDisconnect:
        raise ApiError(400, "bad_upload", "The upload was interrupted; send it again.") from None
    finally:
        out.close()
    if upload.file_field is None:
        raise ApiError(
            400, "bad_upload", f"The form has no file; send the capture zip in the field {file_fields[0]!r}."
        )
    return upload
