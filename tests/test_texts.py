"""Room names and numbers from a drawing's texts (meshmap.layouts.texts)."""

from __future__ import annotations

import pytest

from meshmap.layouts.texts import RoomLabel, parse_label, room_label, text_kind


@pytest.mark.parametrize("text", [
    '4\'8" x 2\'9"', "4' 8\"", "3.20", "3,20", "120640", "3400 x 2100", "1.34 m x 1.39 m", "2,5m", "320 cm",
    "12.5 m²", "12,5 m2", "135 sq ft", "71.25m²", "A = 12.5 m²",
    "1:100", "M 1:50", "Scale 1:200",
    "+3.50", "±0.00", "-1.20", "OKFF +0.00", "H=2.50",
    "EG", "OG 1", "1.OG", "UG", "RDC", "R+1", "Level 2", "Floor 1", "Niveau -1", "2. kerros",
    "", "  ", "x", "m²", "UNDEFINED", "Unnamed",
])
def test_dimensions_areas_scales_and_levels_are_not_names(text):
    assert parse_label(text) == RoomLabel()
    assert text_kind(text) == "other"


@pytest.mark.parametrize("text", ["Room 101", "G01-02", "B-204", "A002", "101", "R2.14", "EG.05", "3-112", "12B"])
def test_room_numbers_go_to_number(text):
    assert parse_label(text) == RoomLabel("", text.removeprefix("Room "))  # "Room" belongs to the number
    assert text_kind(text) == "number"


@pytest.mark.parametrize("text, label", [
    ("A002 Salle TD 71.25 m²", RoomLabel("Salle TD", "A002")),           # one MTEXT: number, name, area
    ("Cuisine\nA-12\n8,4 m²", RoomLabel("Cuisine", "A-12")),            # the same on three lines
    ("R2.14 Labor", RoomLabel("Labor", "R2.14")),
    ("B015 a Sanitaires F", RoomLabel("Sanitaires F", "B015a")),          # a sub-room letter after the number
    ("A018 Salle projets 24 places", RoomLabel("Salle projets", "A018")),  # a capacity
    ("A016 Ingénieur place", RoomLabel("Ingénieur", "A016")),
    ("Placette Interconnexion", RoomLabel("Placette Interconnexion", "")),
    ("Salle à manger", RoomLabel("Salle à manger", "")),
    ("Küche 12,5 m²", RoomLabel("Küche", "")),
    ("Living room 25.3m2", RoomLabel("Living room", "")),
    ('KITCHEN 11\'6" x 9\'2"', RoomLabel("KITCHEN", "")),
    ("Bedroom 2", RoomLabel("Bedroom 2", "")),                          # a count stays in the name
    ("Walk in closet", RoomLabel("Walk in closet", "")),                # "in" is a word, not inches
    ("Nr. 12 Büro", RoomLabel("Büro", "12")),
    ("Salle de bain", RoomLabel("Salle de bain", "")),
    ("MH", RoomLabel("MH", "")), ("WC", RoomLabel("WC", "")), ("ULKOTILA", RoomLabel("ULKOTILA", "")),
    ("Бухгалтерия 204", RoomLabel("Бухгалтерия", "204")),
    ("会议室 A101", RoomLabel("会议室", "A101")),
])
def test_names_and_numbers_in_one_text_in_several_languages(text, label):
    assert parse_label(text) == label
    assert text_kind(text) == "name"


def test_several_texts_in_one_room_keep_name_and_number():
    assert room_label(["B-204", "Office", "12.5 m²", "3.20"]) == RoomLabel("Office", "B-204")
    assert room_label(["4'8\" x 2'9\"", "Kitchen", "Pantry"]) == RoomLabel("Kitchen", "")  # the first name
    assert room_label(["1:100", "+0.00"]) == RoomLabel()
    assert not room_label([])


def test_printed_scales_are_read():
    from meshmap.layouts.texts import scale_of

    assert scale_of("1:100") == 100 and scale_of("M 1:50") == 50 and scale_of("Scale 1 : 200") == 200
    assert scale_of("Kitchen") is None and scale_of("1:0") is None and scale_of("G01-02") is None
