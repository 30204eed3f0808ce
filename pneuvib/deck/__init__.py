"""The deck and the material on it: each deck point's motion, the particle model and its exact derivatives, conveying and screening along the deck."""

from pneuvib.deck.conveying_sensitivity import ConveyingGradient, ConveyingSensitivity, ConveyingVelocities
from pneuvib.deck.deck_motion import DeckPoint, deck_motion, deck_positions
from pneuvib.deck.deck_profile import DEFAULT_POINTS, DeckProfile, Screening, Split, deck_profile
from pneuvib.deck.particle_model import ConveyingResult, DeckHarmonics, ParticleModel

__all__ = [
    "ConveyingGradient",
    "ConveyingResult",
    "ConveyingSensitivity",
    "ConveyingVelocities",
    "DEFAULT_POINTS",
    "DeckHarmonics",
    "DeckPoint",
    "DeckProfile",
    "ParticleModel",
    "Screening",
    "Split",
    "deck_motion",
    "deck_positions",
    "deck_profile",
]
