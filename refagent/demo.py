"""Placeholder demo, replaced by the in-memory protocol demo."""


def main() -> None:
    print("demo")


if __name__ == "__main__":
    main()
