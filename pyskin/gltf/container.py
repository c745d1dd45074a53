"""The glTF container: a .gltf JSON file or a .glb (12-byte header, JSON chunk, optional BIN
chunk), its buffers (data: URIs, the GLB BIN chunk, or files beside it) and image bytes.

Only data: URIs and relative paths inside the file's folder are read: an absolute path, a
URL or a ``..`` that leaves the folder is refused, so a downloaded model cannot read the
user's other files.
"""
from __future__ import annotations

import base64
import binascii
import json
import os
import struct
import urllib.parse
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from .._files import MAX_FILE_BYTES, read_regular_file
from .errors import gltf_error

__all__ = ["GLB_MAGIC", "Document", "read_document"]

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942
BUFFER_MEDIA = ("application/octet-stream", "application/gltf-buffer")
IMAGE_MEDIA = ("image/png", "image/jpeg")
# Extensions pyskin understands or may ignore safely; any other in extensionsRequired is refused.
# (KHR_mesh_quantization: integer and normalized attributes are read like any accessor.)
SUPPORTED_EXTENSIONS = frozenset({"KHR_materials_emissive_strength", "KHR_materials_unlit", "KHR_mesh_quantization"})
# The components (numbers) a whole file may make the reader read, over all its accessors and
# every time one is read (primitives and meshes may name the same accessor again and again: a
# 2 MB file could otherwise ask for gigabytes). Charged before each read allocates.
MAX_TOTAL_COMPONENTS = 1 << 28


class Document:
    """The parsed JSON (``.json``), the file's path and folder, and lazily loaded buffers."""

    def __init__(self, path: Path, doc: Dict[str, Any], bin_chunk: Optional[bytes]) -> None:
        self.path = path
        self.where = str(path)
        self.folder = path.parent
        self.json = doc
        self.bin_chunk = bin_chunk
        self._buffers: Dict[int, bytes] = {}
        self.components_read = 0  # charged by charge(), at most MAX_TOTAL_COMPONENTS

    def charge(self, components: int, where: str, what: str) -> None:
        """Count the components of what about to be read (or built) for where; a ParseError
        naming where, what and the limit once the file's total would pass MAX_TOTAL_COMPONENTS."""
        total = self.components_read + components
        if total > MAX_TOTAL_COMPONENTS:
            raise self.error(where, f"reading {what} ({components} numbers) brings the file's total to {total}, "
                                    f"over the limit of {MAX_TOTAL_COMPONENTS} numbers read per file")
        self.components_read = total

    def error(self, where: Optional[str], reason: str):
        return gltf_error(self.where, where, reason)

    # -- JSON access that never raises anything but ParseError --------------------------------
    def array(self, key: str) -> List[Any]:
        value = self.json.get(key, [])
        if not isinstance(value, list):
            raise self.error(key, "must be an array")
        return value

    def index(self, key: str, value: Any, where: str) -> int:
        """value as an index into self.json[key] (see get_index)."""
        return get_index(self, value, len(self.array(key)), key, where)

    def item(self, key: str, index: Any, where: str) -> Dict[str, Any]:
        """self.json[key][index] as an object; where names the reference for the error."""
        items = self.array(key)
        index = get_index(self, index, len(items), key, where)
        obj = items[index]
        if not isinstance(obj, dict):
            raise self.error(f"{key}[{index}]", "must be an object")
        return obj

    # -- buffers and images -------------------------------------------------------------------
    def buffer(self, index: Any, where: str) -> bytes:
        """The bytes of buffers[index] (exactly byteLength of them)."""
        obj = self.item("buffers", index, where)
        cached = self._buffers.get(index)
        if cached is not None:
            return cached
        place = f"buffers[{index}]"
        length = get_int(self, obj, "byteLength", place, minimum=0)
        uri = obj.get("uri")
        if uri is None:
            if index != 0 or self.bin_chunk is None:
                raise self.error(place, "has no uri and is not the GLB's BIN chunk")
            data = self.bin_chunk
        else:
            data = self.uri_bytes(uri, f"{place}.uri", BUFFER_MEDIA)
        if len(data) < length:
            raise self.error(place, f"byteLength is {length} but the data holds only {len(data)} bytes")
        data = bytes(data[:length])
        self._buffers[index] = data
        return data

    def uri_bytes(self, uri: Any, where: str, media: Tuple[str, ...]) -> bytes:
        """The bytes a data: URI holds or a relative file inside the folder (nothing else)."""
        if not isinstance(uri, str):
            raise self.error(where, "must be a string")
        if uri.startswith("data:"):
            head, sep, payload = uri[5:].partition(",")
            if not sep or not head.endswith(";base64"):
                raise self.error(where, "data: URI must be base64 (data:<type>;base64,...)")
            kind = head[: -len(";base64")]
            if kind not in media:
                raise self.error(where, f"data: URI type {kind[:40]!r} is not one of {', '.join(media)}")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.error(where, "data: URI is not valid base64") from None
        return self._relative_file(uri, where)

    def _relative_file(self, uri: str, where: str) -> bytes:
        shown = uri[:60]
        parsed = urllib.parse.urlsplit(uri)
        if parsed.scheme or parsed.netloc:
            raise self.error(where, f"URI {shown!r} is a URL; only data: URIs and files beside the model are read")
        rel = urllib.parse.unquote(parsed.path)
        if not rel or "\\" in rel or "\x00" in rel or rel.startswith("/") or os.path.isabs(rel):
            raise self.error(where, f"URI {shown!r} is not a relative path inside the model's folder")
        folder = self.folder.resolve()
        target = (folder / rel).resolve()
        try:
            target.relative_to(folder)
        except ValueError:
            raise self.error(where, f"URI {shown!r} leaves the model's folder; refused") from None
        try:
            return read_regular_file(target, MAX_FILE_BYTES,
                                     lambda reason: self.error(where, f"file {shown!r} {reason}"))
        except OSError as e:
            raise self.error(where, f"cannot read {shown!r}: {e.strerror or e}") from None


def get_index(doc: Document, value: Any, count: int, target: str, where: str) -> int:
    """value as an index into target (an array of count items): every glTF index field (a node,
    accessor, material, sampler...) goes through here. Only a JSON integer is an index: not
    true, not 1.0, not "0", not [0]; where names the field for the error."""
    if isinstance(value, bool) or not isinstance(value, int):
        shown = json.dumps(value)[:30] if isinstance(value, (str, list, dict, bool, float)) else repr(value)[:30]
        raise doc.error(where, f"must be an integer index into {target}, not {shown}")
    if not 0 <= value < count:
        shown = str(value) if abs(value) < 10 ** 30 else f"{str(value)[:12]}..."
        raise doc.error(where, f"refers to {target}[{shown}], which does not exist ({count} {target.split('.')[-1]})")
    return value


def get_int(doc: Document, obj: Dict[str, Any], key: str, where: str, *, default: Optional[int] = None,
            minimum: int = 0, maximum: Optional[int] = None) -> int:
    """obj[key] as an int in [minimum, maximum] (default when absent and a default is given)."""
    value = obj.get(key, default)
    if value is None:
        raise doc.error(where, f"lacks {key}")
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**63:
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise doc.error(f"{where}.{key}", f"must be an integer, not {str(value)[:40]!r}")
    if value < minimum or (maximum is not None and value > maximum):
        bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise doc.error(f"{where}.{key}", f"is {value}, must be {bound}")
    return value


def _parse_json(where: str, raw: bytes) -> Dict[str, Any]:
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise gltf_error(where, None, "JSON is not UTF-8") from None
    except json.JSONDecodeError as e:
        raise gltf_error(where, None, f"invalid JSON at character {e.pos}: {e.msg}") from None
    except RecursionError:
        raise gltf_error(where, None, "JSON nests too deeply") from None
    except ValueError as e:  # an integer of more digits than Python converts (4300)
        raise gltf_error(where, None, f"invalid JSON: {str(e).split(';')[0][:100]}") from None
    if not isinstance(doc, dict):
        raise gltf_error(where, None, "JSON top level must be an object")
    return doc


def _parse_glb(where: str, raw: bytes) -> Tuple[bytes, Optional[bytes]]:
    if len(raw) < 12:
        raise gltf_error(where, None, f"GLB header needs 12 bytes, the file has {len(raw)}")
    magic, version, length = struct.unpack_from("<4sII", raw, 0)
    if magic != GLB_MAGIC:
        raise gltf_error(where, None, f"bad GLB magic {magic!r} (expected b'glTF')")
    if version != 2:
        raise gltf_error(where, None, f"GLB version {version} is not supported (only 2)")
    if length != len(raw):
        raise gltf_error(where, None, f"GLB header length {length} differs from the file size {len(raw)}")
    chunks: List[Tuple[int, bytes]] = []
    offset = 12
    while offset < length:
        if offset + 8 > length:
            raise gltf_error(where, f"chunks[{len(chunks)}]", "chunk header runs past the end of the file")
        size, kind = struct.unpack_from("<II", raw, offset)
        if size > length - offset - 8:
            raise gltf_error(where, f"chunks[{len(chunks)}]",
                             f"chunk length {size} runs past the end of the file")
        chunks.append((kind, raw[offset + 8: offset + 8 + size]))
        offset += 8 + size + (-size % 4 if offset + 8 + size < length else 0)
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise gltf_error(where, "chunks[0]", "the first GLB chunk must be JSON")
    bin_chunk = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == CHUNK_BIN else None
    return chunks[0][1], bin_chunk


def read_document(path: Path) -> Document:
    """Read a .gltf or .glb file (by its first bytes: GLB starts with b'glTF') and check
    asset.version and extensionsRequired."""
    where = str(path)
    raw = read_regular_file(path, MAX_FILE_BYTES, lambda reason: gltf_error(where, None, reason))
    if raw[:4] == GLB_MAGIC or path.suffix.lower() == ".glb":
        text, bin_chunk = _parse_glb(where, raw)
    else:
        text, bin_chunk = raw, None
    doc = Document(path, _parse_json(where, text), bin_chunk)
    asset = doc.json.get("asset")
    if not isinstance(asset, dict) or not isinstance(asset.get("version"), str):
        raise doc.error("asset", "lacks asset.version")
    if not asset["version"].startswith("2."):
        raise doc.error("asset.version", f"glTF version {asset['version'][:20]!r} is not supported (only 2.x)")
    required = doc.json.get("extensionsRequired", [])
    if not isinstance(required, list):
        raise doc.error("extensionsRequired", "must be an array")
    for k, e in enumerate(required):
        if not isinstance(e, str):
            raise doc.error(f"extensionsRequired[{k}]", f"must be an extension's name (a string), not {str(e)[:30]}")
    missing = [e[:40] for e in required if e not in SUPPORTED_EXTENSIONS]
    if missing:
        raise doc.error("extensionsRequired", f"needs {', '.join(missing)}, which pyskin does not support")
    return doc
