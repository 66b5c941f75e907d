"""The fenced code blocks of README.md and docs/*.md, for the tests that run or compile them.

A block is (file, line, language, body); `key` names it by file and first line, which is how the
tests' tables refer to a block (a block whose first line changes must be looked at again).
"""
import re
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)


@dataclass
class Block:
    file: str  # relative to the repository root
    line: int  # of the opening fence
    language: str
    body: str
    heading: str  # the nearest heading above the block, any level
    section: str  # the nearest "## " heading above it

    @property
    def first_line(self):
        lines = [l for l in self.body.splitlines() if l.strip()]
        return lines[0].strip() if lines else ""

    @property
    def key(self):
        return f"{self.file}: {self.first_line}"


def documents(root):
    root = Path(root)
    return [root / "README.md"] + sorted((root / "docs").glob("*.md"))


def blocks(root):
    root = Path(root)
    found = []
    for path in documents(root):
        text = path.read_text()
        for m in FENCE.finditer(text):
            before = text[: m.start()]
            headings = re.findall(r"^##+ (.*)$", before, re.M)
            sections = re.findall(r"^## (.*)$", before, re.M)
            found.append(Block(str(path.relative_to(root)), before.count("\n") + 1, m.group(1),
                               m.group(2), headings[-1] if headings else "",
                               sections[-1] if sections else ""))
    return found
