arkiosk_module(protocol KIND protocol)
