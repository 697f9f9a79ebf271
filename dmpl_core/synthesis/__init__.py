"""Transcripts in, editable DMPL policy out (Plan-MCMC), with the metrics and the
N-gram baseline that judge it."""

from dmpl_core.synthesis.alignment import normalized_score, nw_align, nw_score
from dmpl_core.synthesis.andor import AndOrGraph, Pattern, build_graph, pseudo_intent
from dmpl_core.synthesis.evaluate import evaluate, evaluate_summary, observed_acts
from dmpl_core.synthesis.forcing import force, intent_of
from dmpl_core.synthesis.mcmc import Options
from dmpl_core.synthesis.model_replay import ModelReplayer
from dmpl_core.synthesis.ngram import NGramModel, NGramReplayer
from dmpl_core.synthesis.replay import PolicyReplayer
from dmpl_core.synthesis.synthesize import Synthesis, synthesize
from dmpl_core.synthesis.transcripts import (
    Transcript,
    TranscriptFiles,
    TranscriptReader,
    Turn,
    load_files,
    load_transcripts,
    parse_transcript_bytes,
    transcript_from_json,
)

__all__ = [
    "AndOrGraph",
    "ModelReplayer",
    "NGramModel",
    "NGramReplayer",
    "Options",
    "Pattern",
    "PolicyReplayer",
    "Synthesis",
    "Transcript",
    "TranscriptFiles",
    "TranscriptReader",
    "Turn",
    "build_graph",
    "evaluate",
    "evaluate_summary",
    "force",
    "intent_of",
    "load_files",
    "load_transcripts",
    "normalized_score",
    "nw_align",
    "nw_score",
    "observed_acts",
    "parse_transcript_bytes",
    "pseudo_intent",
    "synthesize",
    "transcript_from_json",
]
