from jaxhsv.cli import entry


entry()
