"""The thesis (Yavuz 2016) as data: published numbers and their reproductions."""

__all__: list[str] = []
