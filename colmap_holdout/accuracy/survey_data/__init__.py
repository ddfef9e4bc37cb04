"""The survey quality report's figures (SPEC "What a survey quality report shows").

GSD, tie points and track lengths, the orientation against the DJI gimbal record and the
overlap grid: pure functions on arrays (and pycolmap cameras), each in its own module;
:mod:`colmap_holdout.accuracy.survey_data.fields` assembles align's summary fields and rows.
"""
