"""Room names and numbers from a drawing's texts.

A floor plan's texts are room names ("Kitchen", "Salle TD", "MH"), room numbers ("G01-02",
"B-204", "A002", "101") and much that is neither: dimensions (``4'8" x 2'9"``, ``3.20``,
``120640``, ``3400 x 2100``, ``1.34 m x 1.39 m``), areas (``12.5 m²``, ``12,5 m2``,
``135 sq ft``), scales (``1:100``) and level marks (``+3.50``, ``±0.00``, ``EG``, ``OG 1``,
``Level 2``), and placeholders (``UNDEFINED``). One text may carry several of them ("A002 Salle TD 71.25 m²", one MTEXT):
:func:`parse_label` keeps the number and the name and drops the rest; :func:`room_label`
combines the texts found in one room. Pure functions on strings, no language model: the
patterns know metric and imperial notation and the level words of English, German, French,
Spanish, Italian, Dutch and the Nordic languages.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Literal

__all__ = ["RoomLabel", "parse_label", "room_dimensions", "room_label", "scale_of", "text_kind"]

Kind = Literal["name", "number", "other"]

_DEC = r"\d+(?:[.,]\d+)?"  # 12, 12.5, 12,5
_UNIT = r"(?:mm|cm|m|ft|\'|\"|′|″)"
# feet and inches: 4'8", 4' 8", 4'-8", 12', 8"; metric lengths with a unit: 3.20 m, 320 cm
_LENGTH = (rf"(?:\d+\s*['′]\s*-?\s*(?:\d+(?:\s+\d+/\d+)?\s*[\"″])?|\d+(?:\s+\d+/\d+)?\s*[\"″]"
           rf"|{_DEC}\s*(?:mm|cm|dm|m)\b)")
_AREA_UNIT = (r"(?:m\s*²|m\s*\^?\s*2|sq\.?\s*m|sqm|qm|ft\s*²|ft\s*\^?\s*2|sq\.?\s*f(?:ee)?t\.?|sf|s\.f\.|m\.?\s*q\.?"
              r"|mq|kvm|㎡)")
_PATTERNS = [  # what is not a name nor a number, matched anywhere in a text (case-insensitive)
    # an area: 12.5 m², 12,5 m2, 135 sq ft, A = 12.5 m², NGF: 12,5 m², 71.25m²
    rf"(?:\b(?:a|f|nf|ngf|bgf|nuf|area|surface|fläche|superficie|sup\.?|pinta-ala|yta)\s*[:=]?\s*)?"
    rf"{_DEC}\s*{_AREA_UNIT}(?![a-z])",
    # a dimension pair: 4'8" x 2'9", 3400 x 2100, 1.34 m x 1.39 m, 3,20/4,10
    rf"(?:{_LENGTH}|{_DEC})\s*(?:[x×*/]|by)\s*(?:{_LENGTH}|{_DEC})",
    # a scale: 1:100, M 1:50, Scale 1:100, Maßstab 1 : 50
    r"(?:\b(?:scale|m|maßstab|massstab|échelle|echelle|escala|scala|schaal|mittakaava|skala)\.?\s*)?\b1\s*:\s*\d+",
    # a level mark: +3.50, ±0.00, -1.20 (signed decimal, optionally in metres), OKFF +0.00, FFL 3.50
    rf"(?:\b(?:okff|okrf|okfb|ok|uk|ffl|sfl|fl|el|elev|niv|cote|brh|h|hk)\.?\s*[:=]?\s*)?"
    rf"(?<![\w.,])[+±\-]\s*{_DEC}(?:\s*m\b)?",
    rf"\b(?:okff|okrf|ffl|sfl|brh|elev)\.?\s*[:=]?\s*{_DEC}(?:\s*m\b)?",
    rf"\b(?:h|uk|ok)\s*[:=]\s*{_DEC}(?:\s*m\b)?",  # H=2.50, UK: 0,85 (heights)
    _LENGTH,  # a single length with its unit: 4'8", 3.20 m
    # a capacity: 40 places, 12 Plätze, 20 seats; a trailing "places" whose count the drawing's field left out
    r"\b\d+\s*(?:places?|pl(?:ä|a)tze|seats?|si(?:è|e)ges|postes?|pers\.?|personnes|pax)\b",
    r"(?<=\s)(?:places?|pl(?:ä|a)tze|seats?|si(?:è|e)ges)\s*$",
]
_NOT_A_NAME = re.compile("|".join(f"(?:{p})" for p in _PATTERNS), re.IGNORECASE)
# a whole text that names a level, not a room: EG, OG 1, 1.OG, UG, KG, DG, RDC, R+1, Level 2, Floor 1, Niveau -1
_LEVEL = re.compile(
    r"(?:\d+\s*\.?\s*)?(?:eg|og|ug|kg|dg|rdc|r\s*\+\s*\d+)(?:\s*[+\-]?\s*\d+)?"
    r"|(?:\d+\s*\.?\s*)?(?:level|floor|storey|story|etage|étage|niveau|geschoss|stockwerk|ebene|planta|piso|"
    r"verdieping|kerros|våning|vaaning|etasje)\.?\s*[+\-]?\s*\d+|(?:\d+\s*\.?\s*)(?:obergeschoss|untergeschoss|"
    r"kerros|floor|etage|étage|stock|verdieping|våning)",
    re.IGNORECASE)
# a bare number: a decimal (3.20, 3,20: a length) or a long integer (120640 mm) is a dimension;
# a short integer (101, 7) is a room number
_DECIMAL = re.compile(r"[+\-]?\d+[.,]\d+")
_LONG_INT = re.compile(r"\d{5,}")
# a room number: optional letters (building, floor, wing), digits, optional separated parts:
# G01-02, B-204, A002, 101, 1.23A, EG.05, R2.14, 3-112
_NUMBER = re.compile(r"(?:[A-Z]{1,3}[-. ]?)?\d{1,4}[A-Za-z]?(?:[-./]\d{1,4}[A-Za-z]?)*|\d{1,4}[A-Z]{1,2}")
_NUMBER_WORD = re.compile(r"(?:no|nr|n°|nº|#|room|raum|salle|sala|stanza|ruimte|huone|rum)\.?$", re.IGNORECASE)
_PLACEHOLDER = re.compile(r"undefined|userdefined|unnamed|unknown|untitled|n/?a|tbd|\?+", re.IGNORECASE)
_LETTER = re.compile(r"[^\W\d_]")  # a letter of any script
_UNITS_ONLY = re.compile(rf"(?:{_UNIT}|{_AREA_UNIT}|[x×*=:/,.;()\[\]\-+±~]|\s)*", re.IGNORECASE)


@dataclass(frozen=True)
class RoomLabel:
    """What a room's texts say about it: a name, a number, either or both (``""`` when absent)."""

    name: str = ""
    number: str = ""

    def __bool__(self) -> bool:
        return bool(self.name or self.number)


def parse_label(text: str) -> RoomLabel:
    """The room name and room number one text carries; dimensions, areas, scales and level marks dropped.

    Examples
    --------
    >>> parse_label("A002 Salle TD 71.25 m²")
    RoomLabel(name='Salle TD', number='A002')
    >>> parse_label('4\\'8" x 2\\'9"')
    RoomLabel(name='', number='')
    >>> parse_label("Bedroom 2")
    RoomLabel(name='Bedroom 2', number='')
    """
    names: list[str] = []
    number = ""
    for line in re.split(r"[\r\n|]+|\\P", text):
        line = " ".join(line.split())
        if not line or _LEVEL.fullmatch(line) or _PLACEHOLDER.fullmatch(line):
            continue
        words = _NOT_A_NAME.sub(" ", line).replace("²", " ").split()
        name: list[str] = []
        last = ""  # the number the previous token was, if it was one
        for word in words:
            token = word.strip(",;:()[]")
            after_word = bool(name) and not _NUMBER_WORD.fullmatch(name[-1])
            if token.isdigit() and len(token) <= 2 and after_word:
                name.append(token)  # "Bedroom 2": a short count after a word stays in the name
            elif _is_number(token):
                number, last = number or token, token
                if name and not after_word:  # "Room 101", "Nr. 12": the word belongs to the number
                    name.pop()
                continue
            elif last and number == last and re.fullmatch(r"[a-z]", token):
                number += token  # "B015 a Sanitaires F": room B015a
            elif _LETTER.search(token) and not _UNITS_ONLY.fullmatch(token):
                name.append(token)
            last = ""
        if name and not _LEVEL.fullmatch(" ".join(name)):
            names.append(" ".join(name).strip(" -–,:;"))
    return RoomLabel(" ".join(n for n in names if n), number)


def text_kind(text: str) -> Kind:
    """``"name"`` if the text names a room (with or without a number), ``"number"`` if it is only a room
    number, ``"other"`` for dimensions, areas, scales, level marks and empty texts."""
    label = parse_label(text)
    return "name" if label.name else "number" if label.number else "other"


def room_label(texts: Iterable[str]) -> RoomLabel:
    """One label from all the texts inside a room: the first name and the first number found.

    A room printed as "B-204" above "Office" above "12.5 m²" is ``RoomLabel("Office", "B-204")``.
    """
    name = number = ""
    for text in texts:
        label = parse_label(text)
        name, number = name or label.name, number or label.number
    return RoomLabel(name, number)


def scale_of(text: str) -> float | None:
    """N of a printed drawing scale ``1:N`` ("1:100", "M 1:50", "Scale 1 : 200"), None for any other text."""
    m = re.fullmatch(r"\s*(?:(?:scale|m|maßstab|massstab|échelle|echelle|escala|scala|schaal|mittakaava|skala)\.?\s*)?"
                     r"1\s*:\s*(\d+(?:[.,]\d+)?)\s*", text, re.IGNORECASE)
    return float(m.group(1).replace(",", ".")) if m and float(m.group(1).replace(",", ".")) > 0 else None


_FEET = re.compile(r"(\d+)\s*['′]\s*-?\s*(?:(\d+)\s*[\"″])?")
_METRIC = re.compile(r"(\d+(?:[.,]\d+)?)\s*(mm|cm|m)\b", re.IGNORECASE)


def room_dimensions(text: str) -> tuple[float, float] | None:
    """The two sides in metres of a printed room dimension ``A x B`` with units (``13'9" x 10'1"``,
    ``4.19 m x 3.06 m``, ``419 cm x 306 cm``); None for anything else (a bare ``3400 x 2100`` has no unit)."""
    parts = re.split(r"\s*(?:[x×*]|by)\s*", text.strip(), maxsplit=1)
    if len(parts) != 2:
        return None
    sides = []
    for part in parts:
        feet, metric = _FEET.fullmatch(part), _METRIC.fullmatch(part)
        if feet:
            sides.append((int(feet.group(1)) * 12 + int(feet.group(2) or 0)) * 0.0254)
        elif metric:
            sides.append(float(metric.group(1).replace(",", ".")) * {"mm": 1e-3, "cm": 1e-2, "m": 1.0}[
                metric.group(2).lower()])
        else:
            return None
    return (sides[0], sides[1]) if min(sides) > 0 else None


def _is_number(token: str) -> bool:
    if _DECIMAL.fullmatch(token) and not re.search(r"[A-Za-z]", token):
        return False  # 3.20, 3,20: a length, not a room
    return bool(_NUMBER.fullmatch(token)) and not _LONG_INT.fullmatch(token)
