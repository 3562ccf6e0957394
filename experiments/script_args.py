"""The experiment scripts' argument parser: the script's docstring is its --help."""

import argparse


def parser(doc: str) -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=doc,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
