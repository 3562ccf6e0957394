"""The one writer of the README's generated blocks: the text between a line starting
``<!-- NAME `` and the marker ``<!-- /NAME -->`` is replaced, nothing else is touched."""

from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def write_block(name: str, body: str, readme: Path = README) -> None:
    doc = readme.read_text()
    start = doc.index("\n", doc.index(f"<!-- {name} ")) + 1
    end = doc.index(f"<!-- /{name} -->", start)
    readme.write_text(doc[:start] + body + doc[end:])
