"""The report page of a labelled scan (:func:`write_report`, ``meshmap report``) and what it embeds."""

from meshmap.report.page import report_html, write_report

__all__ = ["report_html", "write_report"]
